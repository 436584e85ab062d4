// The last step of a kapture ingest (--stage all and merge): the split (frames.jsonl,
// split.json with the ingest summary) and provenance.json. Internal to ingest/kapture/.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/split.h"
#include "ingest/kapture/kapture_ingest_context.h"
#include "util/provenance.h"

namespace dnd::kapture {

// Split-level facts gathered from the frames.
struct SplitFacts {
  bool any_binary = false;
  bool any_instance = false;
  std::string sparse_source = "none";
  std::optional<ModelReference> reference;
};


// Writes provenance.json, frames.jsonl and split.json (last) from the written frames in candidate
// order.
void WriteIngestSplit(const IngestContext& ctx, const std::vector<FrameRecord>& frames,
                      const SplitFacts& facts, const KaptureIngestSummary& summary,
                      Provenance provenance);

}  // namespace dnd::kapture
