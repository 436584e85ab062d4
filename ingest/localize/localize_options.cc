#include "ingest/localize/localize_options.h"

#include "util/error.h"

namespace dnd {

void LocalizeOptions::Check() const {
  dnd::Check(!split.empty(), "localize: --split is required");
  dnd::Check(!out.empty(), "localize: --out is required");
  dnd::Check(method == "colmap" || method == "pnp",
             "localize: --method must be colmap or pnp, got '", method, "'");
  dnd::Check(top_k >= 1 && top_k <= 100, "localize: --top-k must be in [1, 100], got ", top_k);
  dnd::Check(max_num_features >= 64 && max_num_features <= 65536,
             "localize: --max-features must be in [64, 65536]");
  dnd::Check(first_octave >= -1 && first_octave <= 4,
             "localize: --sift-first-octave must be in [-1, 4]");
  dnd::Check(vocab_words == 0 || (vocab_words >= 16 && vocab_words <= 1 << 20),
             "localize: --vocab-words must be 0 (auto) or in [16, 1048576]");
  dnd::Check(bow_words >= 8 && bow_words <= 65536, "localize: --bow-words must be in [8, 65536]");
  dnd::Check(ratio > 0 && ratio <= 1, "localize: --ratio must be in (0, 1]");
  dnd::Check(ransac_px > 0, "localize: --ransac-px must be > 0");
  dnd::Check(ransac_iterations >= 10, "localize: --ransac-iterations must be >= 10");
  dnd::Check(min_inliers >= 4, "localize: --min-inliers must be >= 4");
  dnd::Check(num_threads >= 1 && num_threads <= 256, "localize: --threads must be in [1, 256]");
}

}  // namespace dnd
