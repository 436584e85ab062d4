#include "ingest/localize/bow_retrieval.h"

#include <opencv2/features2d.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "util/error.h"

namespace dnd {

namespace {

cv::Mat AsFloat(const cv::Mat& descriptors) {
  cv::Mat out;
  descriptors.convertTo(out, CV_32F);
  return out;
}

std::vector<int> Words(const cv::Mat& descriptors, const cv::Mat& vocabulary) {
  std::vector<int> words;
  if (descriptors.empty()) return words;
  cv::BFMatcher matcher(cv::NORM_L2);
  std::vector<cv::DMatch> matches;
  matcher.match(AsFloat(descriptors), vocabulary, matches);
  for (const cv::DMatch& m : matches) words.push_back(m.trainIdx);
  return words;
}

}  // namespace

BowIndex::BowIndex(const std::vector<cv::Mat>& image_descriptors, int num_words) {
  int64_t total = 0;
  for (const cv::Mat& d : image_descriptors) total += d.rows;
  Check(total > 0, "bag of words: the map images have no descriptors");
  constexpr int64_t kMaxSample = 100000;
  const int64_t stride = std::max<int64_t>(1, (total + kMaxSample - 1) / kMaxSample);
  cv::Mat sample;
  int64_t position = 0;
  for (const cv::Mat& d : image_descriptors) {
    for (int r = 0; r < d.rows; ++r, ++position) {
      if (position % stride == 0) sample.push_back(AsFloat(d.row(r)));
    }
  }
  const int words = std::min<int>(num_words, sample.rows);
  cv::setRNGSeed(0);
  cv::Mat labels;
  cv::kmeans(sample, words, labels,
             cv::TermCriteria(cv::TermCriteria::MAX_ITER | cv::TermCriteria::EPS, 20, 1e-3), 1,
             cv::KMEANS_PP_CENTERS, vocabulary_);
  std::vector<std::vector<int>> image_words;
  std::vector<int> holders(static_cast<size_t>(words), 0);
  for (const cv::Mat& d : image_descriptors) {
    image_words.push_back(Words(d, vocabulary_));
    std::vector<int> unique = image_words.back();
    std::sort(unique.begin(), unique.end());
    unique.erase(std::unique(unique.begin(), unique.end()), unique.end());
    for (const int w : unique) ++holders[w];
  }
  idf_.resize(static_cast<size_t>(words));
  const double images = static_cast<double>(image_descriptors.size());
  for (int w = 0; w < words; ++w)
    idf_[w] = holders[w] > 0 ? static_cast<float>(std::log(images / holders[w])) : 0.0f;
  for (size_t i = 0; i < image_descriptors.size(); ++i) {
    std::vector<float> v(static_cast<size_t>(words), 0.0f);
    for (const int w : image_words[i]) v[w] += idf_[w];
    float norm = 0;
    for (const float x : v) norm += x * x;
    if (norm > 0) {
      for (float& x : v) x /= std::sqrt(norm);
    }
    image_vectors_.push_back(std::move(v));
  }
}

std::vector<float> BowIndex::Vector(const cv::Mat& descriptors) const {
  std::vector<float> v(idf_.size(), 0.0f);
  for (const int w : Words(descriptors, vocabulary_)) v[w] += idf_[w];
  float norm = 0;
  for (const float x : v) norm += x * x;
  if (norm > 0) {
    for (float& x : v) x /= std::sqrt(norm);
  }
  return v;
}

std::vector<int> BowIndex::Query(const cv::Mat& descriptors, int k) const {
  const std::vector<float> q = Vector(descriptors);
  std::vector<std::pair<float, int>> scored;
  for (size_t i = 0; i < image_vectors_.size(); ++i) {
    scored.emplace_back(-std::inner_product(q.begin(), q.end(), image_vectors_[i].begin(), 0.0f),
                        static_cast<int>(i));
  }
  std::sort(scored.begin(), scored.end());
  std::vector<int> out;
  for (size_t i = 0; i < scored.size() && static_cast<int>(i) < k; ++i) {
    if (scored[i].first < 0) out.push_back(scored[i].second);
  }
  return out;
}

}  // namespace dnd
