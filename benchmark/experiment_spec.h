// Experiment files (`benchmark/experiments/NAME.json`), read by `dnd experiment run`.
//
// An experiment file is one JSON object (schema "dnd.experiment", version 1):
//   schema, schema_version  "dnd.experiment", 1
//   name          the experiment's name (file stem by convention), [A-Za-z0-9._-]+
//   title         the table's caption text (the budget and protocol are appended)
//   paper_table   id of the paper's table in paper_values/ ("table1"; "" for none)
//   protocols     [protocol names of `dnd eval --protocol`], the first is the main table
//   budgets       {"smoke"|"quick"|"full": budget}; a budget may set only data size and
//                 training length:
//                   data   {frames, cameras, width, height}  (`dnd synth` flags)
//                   pack   {size, limit-frames}              (`dnd pack` flags)
//                   train  {max-steps, epochs}               (`dnd train` flags)
//   datasets      [dataset], each:
//                   name    [A-Za-z0-9_-]+ (cell names use it)
//                   label   column/block heading in tables (default: name)
//                   paper_dataset  the paper's dataset these rows stand beside ("MS", "Dept")
//                   kind    synth: generate with `dnd synth`, ingest with `dnd ingest kapture`
//                           split: an existing split folder, evaluated as given
//                           tum: a TUM RGB-D sequence through `dnd ingest tum --partition test`:
//                                with "preset", the generator's TUM output (`dnd synth --format
//                                tum`, its first camera's sequence, Kinect model, oracle masks);
//                                with "path", a real sequence folder (rgb.txt, depth.txt,
//                                groundtruth.txt) and optional "masks" (--masks of the ingest)
//                           nyu: NYU Depth v2: "labelled" (nyu_depth_v2_labeled.mat) and
//                                "splits" (splits.mat) through `dnd ingest nyu --labeled` give the
//                                test split (the official 654 images); "raw" (a raw dump scene
//                                folder) through `dnd ingest nyu --raw --partition train --step
//                                10` gives the frames dnd methods train on
//                   A path of kind tum or nyu that is "" or absent (where required) or does not
//                   exist skips that dataset with a one-line message naming it; every path may
//                   be given on the command line (`dnd experiment run --data DATASET.KEY=PATH`).
//                   preset  synth: the generator preset (metro | store)
//                   seeds   synth: [generator seeds], one data cell each (default [1])
//                   test_share  synth: the last share of the capture's time that is test (0.3);
//                           0: the partition is an ingest flag (test-every, test-list,
//                           test-sequences)
//                   synth   synth: {flag: value} more `dnd synth` flags (e.g. crowd)
//                   ingest  synth: {flag: value} more `dnd ingest kapture` flags
//                   path    split: the split folder; tum: the sequence folder (relative to the
//                           experiment file)
//                   masks, labelled, splits, raw   tum / nyu input paths (above)
//                   train_seed  tum with "preset": the generator seed of the train sequence
//                           (`dnd synth --format tum` with the same preset, budget and "synth"
//                           flags, its first camera, oracle masks), ingested with `dnd ingest
//                           tum --partition train` (and the dataset's "ingest" flags) into the
//                           data cell's train_split/, which the train pack is made from; not one
//                           of "seeds", not 20-49 (held-out capture seeds)
//                   train   tum with "path": a real train sequence folder (e.g.
//                           rgbd_dataset_freiburg3_walking_static, a train sequence of
//                           ingest/tum/lists/tum_walking_split.txt), ingested the same way;
//                           "train_masks": its person masks (optional; without them NSC has no
//                           people). One train sequence per dataset (a pack is made from one
//                           split). --data NAME.train=DIR[,NAME.train_masks=DIR]
//                   A tum dataset without a train sequence runs every method but the dnd ones,
//                   and the table's note names the key to give.
//                   raw_ingest  nyu: {flag: value} more `dnd ingest nyu --raw` flags
//   methods       [method], each:
//                   name    [A-Za-z0-9_-]+ (cell names use it)
//                   label   row heading in tables (default: name)
//                   paper_row  the paper's row this method reproduces (informative)
//                   kind    baseline: `dnd baseline` (flags in "baseline", "method" required)
//                           dnd: `dnd pack` + `dnd train` + `dnd predict` (flags in "train",
//                                "predict"), one cell per training seed
//                           external: predictions made elsewhere, folder in "pred" ("{dataset}"
//                                and "{seed}" are replaced; relative to the experiment file)
//                   seeds   dnd: [training seeds] (default [1]); spread is over data and
//                           training seeds
//                   baseline / train / predict / eval  {flag: value} flags of that command
//                           (train may set "method": completion | supervised_mono, the
//                           learned baselines of `dnd train --method`)
//                           (strings, numbers, or true for a bare flag); the runner's own
//                           flags (--out, --split, --pack, --model, --pred, --max-minutes...)
//                           are refused
//                   compare_to  name of a method: each cell is also compared with that
//                           method's cell of the same dataset and seeds (`dnd compare`)
//   metrics       [metric names of RESULT.json] table columns, in order (default: the paper's
//                 seven: abs_rel, sq_rel, rmse_m, rmse_log, delta1, delta2, delta3)
//   sweep         optional: every method is run at each point of a sweep over sparse inputs
//                 (a method "m" becomes "m-<point>", labelled "<label>, <point label>"):
//                   name      what varies ("sparse points", "orientation error")
//                   x_label   the curves' x axis ("uniform points per frame")
//                   log_x     true: the curves' x axis is log10
//                   paper_parameter  the paper rows' parameter that is x (orientation_error_deg)
//                   points    [{name [A-Za-z0-9_-]+, label, x (number, or absent: a point in the
//                             tables but not on the curves), sparse_variant (a variant of the
//                             dataset's sparse_variants; "" or absent: the split's own sparse),
//                             eval ({flag: value} more `dnd eval` flags of the point, e.g.
//                             {"mask-morph": "erode:2"}; a method may not set them too)}]
//                 baselines get --sparse-variant; dnd methods train once per (dataset, seed,
//                 method, training seed) in a cell train.<...> shared by the points, and each
//                 point packs the test partition with its variant and predicts
//   crowd_split   optional crowd density (share of person pixels, e.g. 0.12): the report adds
//                 every method's table on the frames at or above it and on the rest
// Datasets of kind synth may also give
//   sparse_variants  [{name, sparsify: {flag: value}, poses_from}]: `dnd sparsify` runs on the
//                 split in the data cell after the ingest (--split and --sparse-variant set by
//                 the runner); with poses_from (the name of one of the dataset's localizations,
//                 and "from-model": true) it runs in a cell of its own after that localization,
//                 with --poses LOC/poses.jsonl
//   localize      [{name, localize: {flag: value}}]: `dnd localize` of the test frames against
//                 the map (the ingest needs "map-images": "train"), one cell each; its recall
//                 bins (LOC/summary.json) are a table of their own
// Unknown keys are errors (a typo must not silently fall back to a default).
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace dnd {

// Command flags of a method or dataset, as written in the file ({flag: value}).
using FlagMap = nlohmann::json;

// What one budget may change: data size and training length.
struct ExperimentBudget {
  std::string name;
  FlagMap data = nlohmann::json::object();
  FlagMap pack = nlohmann::json::object();
  FlagMap train = nlohmann::json::object();
};

// One dataset of an experiment.
struct ExperimentDataset {
  std::string name;
  std::string label;
  std::string paper_dataset;
  std::string kind;  // synth | split | tum | nyu
  // The generator preset of generated data (kind synth, tum with a preset; cell names then
  // carry the seed); empty for given data.
  std::string preset;
  std::vector<int64_t> seeds;
  double test_share = 0.3;
  FlagMap synth = nlohmann::json::object();
  FlagMap ingest = nlohmann::json::object();
  std::filesystem::path split_path;  // kind split, absolute
  // kind synth: sparse variants the data cell adds with `dnd sparsify` (name, flags).
  std::vector<std::pair<std::string, FlagMap>> sparse_variants;
  // kind synth: the variants made from a localization's poses (variant -> localization name);
  // each is made in its own cell after that localization instead of in the data cell.
  std::map<std::string, std::string> variant_poses_from;
  // kind synth: localizations of the test frames against the train frames' map, one cell each
  // (name, `dnd localize` flags).
  std::vector<std::pair<std::string, FlagMap>> localizations;
  // kinds tum and nyu: the input paths by key (path, masks, train, train_masks, labelled, splits,
  // raw), absolute.
  std::map<std::string, std::filesystem::path> inputs;
  FlagMap raw_ingest = nlohmann::json::object();
  // kind tum with a preset: the generator seed of the train sequence dnd methods train on (-1:
  // none). Given data names its train sequence in inputs["train"] (and "train_masks").
  int64_t train_seed = -1;
  // Why dnd methods do not run on this dataset (kind tum without a train sequence); empty: they
  // do. The other methods still run.
  std::string no_training;
  // Why the dataset is skipped (a path not given or missing); empty: it runs.
  std::string skipped;
  // The keys of the paths that were not given or are missing.
  std::vector<std::string> skipped_keys;
};

// One method (a table row) of an experiment.
struct ExperimentMethod {
  std::string name;
  std::string label;
  std::string paper_row;
  std::string kind;  // baseline | dnd | external
  std::vector<int64_t> seeds;
  FlagMap baseline = nlohmann::json::object();
  FlagMap train = nlohmann::json::object();
  FlagMap predict = nlohmann::json::object();
  FlagMap eval = nlohmann::json::object();
  std::string pred;  // external: folder pattern, absolute after reading
  std::string compare_to;
  // Set on the methods a sweep made: the method it came from, its point, the point's x (NaN:
  // not on the curves) and sparse variant ("" for the split's own sparse input).
  std::string sweep_base;
  std::string sweep_base_label;
  std::string sweep_point;
  double sweep_x = std::numeric_limits<double>::quiet_NaN();
  std::string sparse_variant;
};

// One point of a sweep.
struct SweepPoint {
  std::string name;
  std::string label;
  double x = std::numeric_limits<double>::quiet_NaN();
  std::string sparse_variant;
  // More `dnd eval` flags of this point's cells.
  FlagMap eval = nlohmann::json::object();
};

// A sweep over sparse inputs (empty points: none).
struct ExperimentSweep {
  std::string name;
  std::string x_label;
  bool log_x = false;
  std::string paper_parameter;
  std::vector<SweepPoint> points;
};

// A whole experiment file.
struct ExperimentSpec {
  std::filesystem::path path;
  std::string name;
  std::string title;
  std::string paper_table;
  std::vector<std::string> protocols;
  std::map<std::string, ExperimentBudget> budgets;
  std::vector<ExperimentDataset> datasets;
  std::vector<ExperimentMethod> methods;
  std::vector<std::string> metrics;
  ExperimentSweep sweep;
  // Crowd density share splitting the report's crowd tables; NaN: none.
  double crowd_split = std::numeric_limits<double>::quiet_NaN();
  // The JSON that was parsed (after --data overrides), as DIR/experiment.json records it.
  nlohmann::json source;

  // Returns the method named `name`, or nullptr.
  const ExperimentMethod* FindMethod(const std::string& name) const;
};

// Parses an experiment; `source` names it in errors, relative paths are taken from `dir`.
// Throws dnd::Error naming the file and the first bad field.
ExperimentSpec ParseExperimentSpec(const nlohmann::json& json, const std::string& source,
                                   const std::filesystem::path& dir);

// Reads and parses an experiment file; `data_paths` ("DATASET.KEY" -> path, relative to the
// working directory) set dataset paths before parsing (`dnd experiment run --data`).
ExperimentSpec ReadExperimentSpec(const std::filesystem::path& path,
                                  const std::map<std::string, std::string>& data_paths = {});

// Parses "DATASET.KEY=PATH,..." of `--data`; throws dnd::Error naming the bad item.
std::map<std::string, std::string> ParseDataPaths(const std::string& text);

// The folder of the shipped experiment files (benchmark/experiments in the source tree).
std::filesystem::path ExperimentsDirectory();

// Returns the file of NAME|FILE: an existing path as given, else ExperimentsDirectory()/NAME.json;
// throws dnd::Error listing the shipped names when neither exists.
std::filesystem::path ResolveExperimentFile(const std::string& name_or_file);

// Returns the names of the shipped experiment files, sorted.
std::vector<std::string> ShippedExperimentNames();

// Returns `flags` as command-line arguments: {"resnet": 18} -> "--resnet 18"; a fractional number
// in the shortest text that reads back as the same double ({"r": 0.1} -> "--r 0.1"); true ->
// "--flag"; false -> nothing; keys in sorted order. Throws dnd::Error naming `source` for other
// types.
std::vector<std::string> FlagsToArgs(const FlagMap& flags, const std::string& source);

}  // namespace dnd
