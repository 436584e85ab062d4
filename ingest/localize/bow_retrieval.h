// Global-descriptor image retrieval for `dnd localize --method pnp`: a bag of visual words over
// SIFT descriptors.
//
// Vocabulary: OpenCV k-means (k-means++ seeding, cv::RNG seed 0, 20 iterations, 1 attempt) on
// at most 100000 of the map's descriptors (every n-th, in image order) as float. Each image is
// the histogram of its descriptors' nearest words (hard assignment, brute-force L2), weighted by
// tf-idf (idf = ln(map images / map images that hold the word)) and L2-normalised; a query's
// similarity to a map image is the dot product of their vectors, and the top K map images by
// similarity (ties by map order) are retrieved.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace dnd {

// A bag-of-words index over the map's images.
class BowIndex {
 public:
  // Builds the vocabulary (`num_words`) from `image_descriptors` (one CV_8U or CV_32F matrix of
  // 128 columns per map image) and indexes those images.
  BowIndex(const std::vector<cv::Mat>& image_descriptors, int num_words);

  // Returns the positions of the `k` map images most similar to `descriptors`, best first.
  std::vector<int> Query(const cv::Mat& descriptors, int k) const;

  // Returns the number of words of the vocabulary.
  int num_words() const { return vocabulary_.rows; }

 private:
  // Returns the tf-idf-weighted, L2-normalised word histogram of `descriptors`.
  std::vector<float> Vector(const cv::Mat& descriptors) const;

  cv::Mat vocabulary_;
  std::vector<float> idf_;
  std::vector<std::vector<float>> image_vectors_;
};

}  // namespace dnd
