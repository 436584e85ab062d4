// The stages of a sharded kapture ingest (see ingest/kapture/kapture_ingest.h): --stage model,
// --stage frames --shard I/N and --stage merge. Internal to ingest/kapture/.
#pragma once

#include "ingest/kapture/kapture_ingest_context.h"
#include "util/provenance.h"

namespace dnd::kapture {

// --stage model: selection, rgb images for COLMAP, the model and its static points, the plan.
KaptureIngestSummary IngestModelStage(IngestContext& ctx, Provenance provenance);

// --stage frames --shard I/N: every frame of the shard (stages 1 and 3), its done marker, and
// the shard record.
KaptureIngestSummary IngestFramesStage(IngestContext& ctx, Provenance provenance);

// --stage merge: shard records -> split.json.
KaptureIngestSummary IngestMergeStage(IngestContext& ctx, Provenance provenance);

}  // namespace dnd::kapture
