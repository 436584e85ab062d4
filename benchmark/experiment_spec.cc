#include "benchmark/experiment_spec.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

#include "metrics/depth_metrics.h"
#include "metrics/protocol.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/string_util.h"

namespace dnd {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Flags the runner sets itself; an experiment may not set them (or, for wall caps, at all).
const std::set<std::string>& RunnerOwnedFlags() {
  static const std::set<std::string> flags = {"out",
                                              "split",
                                              "pack",
                                              "model",
                                              "pred",
                                              "input",
                                              "masks",
                                              "preset",
                                              "format",
                                              "seed",
                                              "max-minutes",
                                              "quiet",
                                              "name",
                                              "resume",
                                              "partition",
                                              "method",
                                              "protocol",
                                              "test-last-share",
                                              "test-time-range",
                                              "overwrite",
                                              "world-up-from"};
  return flags;
}

void CheckKeys(const json& object, const std::set<std::string>& allowed, const std::string& where) {
  Check(object.is_object(), where, ": must be a JSON object");
  for (const auto& [key, value] : object.items()) {
    if (allowed.count(key) == 0) {
      std::string names;
      for (const std::string& name : allowed) names += (names.empty() ? "" : ", ") + name;
      Fail(where, ": unknown key '", key, "' (known: ", names, ")");
    }
  }
}

std::string GetString(const json& object, const char* key, const std::string& where,
                      const std::string& fallback, bool required = false) {
  if (!object.contains(key)) {
    Check(!required, where, ": '", key, "' is required");
    return fallback;
  }
  Check(object.at(key).is_string(), where, ": '", key, "' must be a string");
  return object.at(key).get<std::string>();
}

std::string CheckedName(const json& object, const std::string& where) {
  const std::string name = GetString(object, "name", where, "", true);
  bool ok = !name.empty();
  for (char c : name) {
    ok = ok && (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-');
  }
  Check(ok, where, ": name '", name, "' must be [A-Za-z0-9_-]+");
  return name;
}

std::vector<int64_t> GetSeeds(const json& object, const std::string& where) {
  if (!object.contains("seeds")) return {1};
  const json& seeds = object.at("seeds");
  Check(seeds.is_array() && !seeds.empty(), where, ": 'seeds' must be a non-empty array");
  std::vector<int64_t> out;
  for (const json& seed : seeds) {
    Check(seed.is_number_integer() && seed.get<int64_t>() >= 0, where,
          ": 'seeds' must hold non-negative integers");
    out.push_back(seed.get<int64_t>());
  }
  std::set<int64_t> unique(out.begin(), out.end());
  Check(unique.size() == out.size(), where, ": 'seeds' repeats a seed");
  return out;
}

// Reads a {flag: value} object and checks it against the runner's own flags.
FlagMap GetFlags(const json& object, const char* key, const std::string& where,
                 const std::set<std::string>& only = {}) {
  if (!object.contains(key)) return json::object();
  const json& flags = object.at(key);
  const std::string inner = where + "." + key;
  Check(flags.is_object(), inner, ": must be a JSON object of {flag: value}");
  for (const auto& [flag, value] : flags.items()) {
    Check(!flag.empty() && flag[0] != '-', inner, ": write flag '", flag, "' without dashes");
    if (!only.empty()) {
      Check(only.count(flag) == 1, inner, ": a budget may not set '", flag,
            "' (only data size and training length)");
    } else {
      Check(RunnerOwnedFlags().count(flag) == 0, inner, ": '", flag,
            "' is set by the runner (or not allowed: training uses step budgets)");
    }
  }
  FlagsToArgs(flags, inner);  // checks the value types
  return flags;
}

// Reads the list `key` of `object`: [{name, <flags_key>: {flag: value}, <more_keys>}] with
// unique names and the flags of `command` in `allowed` (the runner sets the others).
std::vector<std::pair<std::string, FlagMap>> GetNamedFlagList(
    const json& object, const char* key, const char* flags_key,
    const std::set<std::string>& more_keys, const std::set<std::string>& allowed,
    const char* command, const std::string& where) {
  std::vector<std::pair<std::string, FlagMap>> items;
  if (!object.contains(key)) return items;
  const json& list = object.at(key);
  Check(list.is_array(), where, ": '", key, "' must be an array");
  std::set<std::string> item_keys = more_keys;
  item_keys.insert({"name", flags_key});
  std::set<std::string> names;
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string at = where + ": " + key + "[" + std::to_string(i) + "]";
    CheckKeys(list[i], item_keys, at);
    const std::string name = CheckedName(list[i], at);
    Check(names.insert(name).second, at, ": '", name, "' appears twice");
    const json flags = list[i].contains(flags_key) ? list[i].at(flags_key) : json::object();
    Check(flags.is_object(), at, ": '", flags_key, "' must be a JSON object of {flag: value}");
    for (const auto& [flag, value] : flags.items()) {
      Check(allowed.count(flag) == 1, at, ": ", command, " flag '", flag,
            "' is not allowed (--split and the outputs are set by the runner)");
    }
    FlagsToArgs(flags, at);  // checks the value types
    items.push_back({name, flags});
  }
  return items;
}

// A dataset's sparse_variants: [{name, sparsify: {flag: value}, poses_from}] of `dnd sparsify`.
// Variants with "poses_from" (a localization's name) are entered into `poses_from_of`.
std::vector<std::pair<std::string, FlagMap>> GetSparseVariants(
    const json& object, const std::string& where,
    std::map<std::string, std::string>* poses_from_of) {
  static const std::set<std::string> allowed = {
      "from",        "uniform",    "seed",  "from-model", "colmap-model", "poses",
      "pose-source", "rotate-deg", "top-k", "partition",  "format",       "scale"};
  const std::vector<std::pair<std::string, FlagMap>> variants = GetNamedFlagList(
      object, "sparse_variants", "sparsify", {"poses_from"}, allowed, "sparsify", where);
  for (size_t i = 0; i < variants.size(); ++i) {
    const std::string at = where + ": sparse_variants[" + std::to_string(i) + "]";
    const std::string poses_from =
        GetString(object.at("sparse_variants")[i], "poses_from", at, "");
    if (poses_from.empty()) continue;
    const FlagMap& flags = variants[i].second;
    Check(flags.contains("from-model") && !flags.contains("poses") &&
              !flags.contains("rotate-deg"),
          at, ": 'poses_from' needs \"from-model\": true and no 'poses' or 'rotate-deg' (the ",
          "runner passes the localization's poses)");
    (*poses_from_of)[variants[i].first] = poses_from;
  }
  return variants;
}

// A dataset's localize: [{name, localize: {flag: value}}] of `dnd localize` (--vocab-cache is
// the runner's: the cell's own folder).
std::vector<std::pair<std::string, FlagMap>> GetLocalizations(const json& object,
                                                              const std::string& where) {
  static const std::set<std::string> allowed = {
      "method",      "top-k",     "vocab-words", "bow-words", "max-features",
      "min-inliers", "ransac-px", "threads",     "colmap-binary"};
  return GetNamedFlagList(object, "localize", "localize", {}, allowed, "localize", where);
}

ExperimentSweep ParseSweep(const json& object, const std::string& where) {
  CheckKeys(object, {"name", "x_label", "log_x", "paper_parameter", "points"}, where);
  ExperimentSweep sweep;
  sweep.name = GetString(object, "name", where, "", true);
  sweep.x_label = GetString(object, "x_label", where, sweep.name);
  sweep.paper_parameter = GetString(object, "paper_parameter", where, "");
  if (object.contains("log_x")) {
    Check(object.at("log_x").is_boolean(), where, ": 'log_x' must be true or false");
    sweep.log_x = object.at("log_x").get<bool>();
  }
  Check(object.contains("points") && object.at("points").is_array() && !object.at("points").empty(),
        where, ": 'points' must be a non-empty array");
  std::set<std::string> names;
  for (size_t i = 0; i < object.at("points").size(); ++i) {
    const json& p = object.at("points")[i];
    const std::string at = where + ".points[" + std::to_string(i) + "]";
    CheckKeys(p, {"name", "label", "x", "sparse_variant", "eval"}, at);
    SweepPoint point;
    point.name = CheckedName(p, at);
    Check(names.insert(point.name).second, at, ": point '", point.name, "' appears twice");
    point.label = GetString(p, "label", at, point.name);
    point.sparse_variant = GetString(p, "sparse_variant", at, "");
    point.eval = GetFlags(p, "eval", at);
    if (p.contains("x")) {
      Check(p.at("x").is_number() && std::isfinite(p.at("x").get<double>()), at,
            ": 'x' must be a number");
      point.x = p.at("x").get<double>();
      Check(!sweep.log_x || point.x > 0, at, ": 'x' must be > 0 with log_x");
    }
    sweep.points.push_back(point);
  }
  return sweep;
}

// Every method at every point of the sweep (see the file format in experiment_spec.h).
std::vector<ExperimentMethod> ExpandSweep(const std::vector<ExperimentMethod>& methods,
                                          const ExperimentSweep& sweep) {
  std::vector<ExperimentMethod> expanded;
  for (const ExperimentMethod& method : methods) {
    for (const SweepPoint& point : sweep.points) {
      ExperimentMethod m = method;
      m.name = method.name + "-" + point.name;
      m.label = method.label + ", " + point.label;
      if (!method.compare_to.empty()) m.compare_to = method.compare_to + "-" + point.name;
      m.sweep_base = method.name;
      m.sweep_base_label = method.label;
      m.sweep_point = point.name;
      m.sweep_x = point.x;
      m.sparse_variant = point.sparse_variant;
      for (const auto& [flag, value] : point.eval.items()) {
        Check(!method.eval.contains(flag), "method '", method.name, "': eval flag '", flag,
              "' is also set by sweep point '", point.name, "'");
        m.eval[flag] = value;
      }
      if (m.kind == "baseline" && !point.sparse_variant.empty()) {
        m.baseline["sparse-variant"] = point.sparse_variant;
      }
      expanded.push_back(m);
    }
  }
  return expanded;
}

ExperimentBudget ParseBudget(const std::string& name, const json& object,
                             const std::string& where) {
  CheckKeys(object, {"data", "pack", "train"}, where);
  ExperimentBudget budget;
  budget.name = name;
  budget.data = GetFlags(object, "data", where, {"frames", "cameras", "width", "height"});
  budget.pack = GetFlags(object, "pack", where, {"size", "limit-frames"});
  budget.train = GetFlags(object, "train", where, {"max-steps", "epochs"});
  return budget;
}

// Reads the input path `key` of a tum / nyu dataset into d->inputs; a path that is required and
// not given, or given and missing, is added to `*skipped` with `what` it should be.
void ReadInputPath(const json& object, const char* key, const char* what, bool required,
                   const fs::path& dir, const std::string& at, ExperimentDataset* d,
                   std::vector<std::string>* skipped) {
  const std::string path = GetString(object, key, at, "");
  if (path.empty()) {
    if (required) skipped->push_back(std::string(key) + " (" + what + ") not given");
    if (required) d->skipped_keys.push_back(key);
    return;
  }
  const fs::path absolute = fs::absolute(dir / path).lexically_normal();
  if (!fs::exists(absolute)) {
    skipped->push_back(std::string(key) + " " + absolute.string() + " does not exist");
    d->skipped_keys.push_back(key);
    return;
  }
  d->inputs[key] = absolute;
}

// A generated tum dataset's train_seed: the generator seed of its train sequence, which must be
// none of the test seeds and outside the held-out capture seeds 20-49.
int64_t GetTrainSeed(const json& object, const std::vector<int64_t>& test_seeds,
                     const std::string& at) {
  const json& seed = object.at("train_seed");
  Check(seed.is_number_integer() && seed.get<int64_t>() >= 0, at,
        ": 'train_seed' must be a non-negative integer");
  const int64_t value = seed.get<int64_t>();
  Check(std::find(test_seeds.begin(), test_seeds.end(), value) == test_seeds.end(), at,
        ": 'train_seed' ", value, " is also a test seed (DnD would train on the test sequence)");
  Check(value < 20 || value > 49, at, ": 'train_seed' ", value,
        " is a held-out capture seed (20-49 are never trained on)");
  return value;
}

ExperimentDataset ParseDataset(const json& object, const std::string& where, const fs::path& dir) {
  CheckKeys(
      object,
      {"name", "label", "kind", "preset", "seeds", "test_share", "synth", "ingest", "path",
       "paper_dataset", "sparse_variants", "localize", "masks", "labelled", "splits", "raw",
       "raw_ingest", "train_seed", "train", "train_masks"},
      where);
  ExperimentDataset d;
  d.name = CheckedName(object, where);
  const std::string at = where + " (" + d.name + ")";
  d.label = GetString(object, "label", at, d.name);
  d.paper_dataset = GetString(object, "paper_dataset", at, "");
  d.kind = GetString(object, "kind", at, "", true);
  auto refuse = [&](std::initializer_list<const char*> keys) {
    for (const char* key : keys) {
      Check(!object.contains(key), at, ": '", key, "' does not apply to kind ", d.kind);
    }
  };
  if (d.kind == "synth") {
    d.preset = GetString(object, "preset", at, "", true);
    Check(d.preset == "metro" || d.preset == "store", at, ": preset must be metro or store");
    d.seeds = GetSeeds(object, at);
    if (object.contains("test_share")) {
      Check(object.at("test_share").is_number(), at, ": 'test_share' must be a number");
      d.test_share = object.at("test_share").get<double>();
    }
    d.synth = GetFlags(object, "synth", at);
    d.ingest = GetFlags(object, "ingest", at);
    bool ingest_partition = false;
    for (const char* flag : {"test-every", "test-list", "test-sequences"}) {
      ingest_partition = ingest_partition || d.ingest.contains(flag);
    }
    Check((d.test_share > 0 && d.test_share < 1) || (d.test_share == 0 && ingest_partition), at,
          ": 'test_share' must be in (0, 1), or 0 with a partition in 'ingest' (test-every, "
          "test-list, test-sequences)");
    d.sparse_variants = GetSparseVariants(object, at, &d.variant_poses_from);
    d.localizations = GetLocalizations(object, at);
    Check(d.localizations.empty() || d.ingest.value("map-images", std::string()) == "train", at,
          ": 'localize' needs \"ingest\": {\"map-images\": \"train\"} (the map must not hold "
          "the queries)");
    for (const auto& [variant, localization] : d.variant_poses_from) {
      bool known = false;
      for (const auto& entry : d.localizations) known = known || entry.first == localization;
      Check(known, at, ": sparse variant '", variant, "' takes its poses from localization '",
            localization, "', which 'localize' does not declare");
    }
    refuse({"path", "masks", "labelled", "splits", "raw", "raw_ingest", "train_seed", "train",
            "train_masks"});
  } else if (d.kind == "split") {
    const std::string path = GetString(object, "path", at, "", true);
    d.split_path = fs::absolute(dir / path).lexically_normal();
    d.seeds = {0};
    for (const char* key : {"preset", "seeds", "test_share", "synth", "ingest", "sparse_variants",
                            "localize", "masks", "labelled", "splits", "raw", "raw_ingest",
                            "train_seed", "train", "train_masks"}) {
      Check(!object.contains(key), at, ": '", key,
            "' is not for kind split (a given split is never rewritten)");
    }
  } else if (d.kind == "tum") {
    d.ingest = GetFlags(object, "ingest", at);
    refuse({"test_share", "sparse_variants", "localize", "labelled", "splits", "raw",
            "raw_ingest"});
    std::vector<std::string> skipped;
    if (object.contains("preset")) {
      d.preset = GetString(object, "preset", at, "", true);
      Check(d.preset == "metro" || d.preset == "store", at, ": preset must be metro or store");
      Check(!object.contains("path") && !object.contains("masks"), at,
            ": give either 'preset' (generated) or 'path' (a real sequence), not both");
      d.seeds = GetSeeds(object, at);
      d.synth = GetFlags(object, "synth", at);
      Check(!object.contains("train") && !object.contains("train_masks"), at,
            ": a generated dataset takes 'train_seed' (its train sequence), not 'train'");
      if (object.contains("train_seed")) d.train_seed = GetTrainSeed(object, d.seeds, at);
    } else {
      refuse({"seeds", "synth", "train_seed"});
      d.seeds = {0};
      ReadInputPath(object, "path", "a TUM RGB-D sequence folder", true, dir, at, &d, &skipped);
      ReadInputPath(object, "masks", "person masks", false, dir, at, &d, &skipped);
      ReadInputPath(object, "train", "a TUM RGB-D train sequence folder", false, dir, at, &d,
                    &skipped);
      if (GetString(object, "train", at, "").empty()) {
        Check(GetString(object, "train_masks", at, "").empty(), at,
              ": 'train_masks' needs 'train'");
      } else {
        ReadInputPath(object, "train_masks", "person masks of the train sequence", false, dir, at,
                      &d, &skipped);
      }
    }
    if (d.train_seed < 0 && d.inputs.count("train") == 0) {
      d.no_training = "dnd methods need a train sequence: " +
                      std::string(d.preset.empty() ? "train (a TUM RGB-D train sequence folder)"
                                                   : "train_seed") +
                      " not given";
    }
    for (const std::string& reason : skipped) d.skipped += (d.skipped.empty() ? "" : "; ") + reason;
  } else if (d.kind == "nyu") {
    d.ingest = GetFlags(object, "ingest", at);
    d.raw_ingest = GetFlags(object, "raw_ingest", at);
    refuse({"preset", "seeds", "test_share", "synth", "sparse_variants", "localize", "masks",
            "path", "train_seed", "train", "train_masks"});
    d.seeds = {0};
    std::vector<std::string> skipped;
    ReadInputPath(object, "labelled", "nyu_depth_v2_labeled.mat", true, dir, at, &d, &skipped);
    ReadInputPath(object, "splits", "the official splits.mat", true, dir, at, &d, &skipped);
    ReadInputPath(object, "raw", "a raw dump scene folder", true, dir, at, &d, &skipped);
    for (const std::string& reason : skipped) d.skipped += (d.skipped.empty() ? "" : "; ") + reason;
  } else {
    Fail(at, ": kind must be synth, split, tum or nyu, got '", d.kind, "'");
  }
  return d;
}

ExperimentMethod ParseMethod(const json& object, const std::string& where, const fs::path& dir) {
  CheckKeys(object,
            {"name", "label", "kind", "seeds", "baseline", "train", "predict", "eval", "pred",
             "compare_to", "paper_row"},
            where);
  ExperimentMethod m;
  m.name = CheckedName(object, where);
  const std::string at = where + " (" + m.name + ")";
  m.label = GetString(object, "label", at, m.name);
  m.paper_row = GetString(object, "paper_row", at, "");
  m.kind = GetString(object, "kind", at, "", true);
  m.eval = GetFlags(object, "eval", at);
  m.compare_to = GetString(object, "compare_to", at, "");
  auto refuse = [&](const char* key) {
    Check(!object.contains(key), at, ": '", key, "' does not apply to kind ", m.kind);
  };
  if (m.kind == "baseline") {
    Check(object.contains("baseline") && object.at("baseline").is_object() &&
              object.at("baseline").contains("method"),
          at, ": kind baseline needs \"baseline\": {\"method\": NAME}");
    json flags = object.at("baseline");
    Check(flags.at("method").is_string(), at, ": baseline.method must be a string");
    m.baseline = flags;
    json rest = flags;
    rest.erase("method");
    GetFlags(json{{"baseline", rest}}, "baseline", at);
    for (const char* key : {"seeds", "train", "predict", "pred"}) refuse(key);
    m.seeds = {0};
  } else if (m.kind == "dnd") {
    m.seeds = GetSeeds(object, at);
    // `dnd train --method` (dnd | completion | supervised_mono) is the method's own choice.
    json train = object.value("train", json::object());
    const bool has_method = train.is_object() && train.contains("method");
    Check(!has_method || train.at("method").is_string(), at, ": train.method must be a string");
    if (has_method) train.erase("method");
    m.train = GetFlags(json{{"train", train}}, "train", at);
    if (has_method) m.train["method"] = object.at("train").at("method");
    m.predict = GetFlags(object, "predict", at);
    for (const char* key : {"baseline", "pred"}) refuse(key);
  } else if (m.kind == "external") {
    const std::string pred = GetString(object, "pred", at, "", true);
    m.pred = pred.empty() || pred[0] == '/' ? pred : (dir / pred).lexically_normal().string();
    m.seeds = {0};
    for (const char* key : {"seeds", "baseline", "train", "predict"}) refuse(key);
  } else {
    Fail(at, ": kind must be baseline, dnd or external, got '", m.kind, "'");
  }
  return m;
}

}  // namespace

const ExperimentMethod* ExperimentSpec::FindMethod(const std::string& method_name) const {
  for (const ExperimentMethod& method : methods) {
    if (method.name == method_name) return &method;
  }
  return nullptr;
}

std::vector<std::string> FlagsToArgs(const FlagMap& flags, const std::string& source) {
  std::vector<std::string> args;
  for (const auto& [flag, value] : flags.items()) {  // nlohmann objects iterate sorted
    if (value.is_boolean()) {
      if (value.get<bool>()) args.push_back("--" + flag);
      continue;
    }
    std::string text;
    if (value.is_string()) {
      text = value.get<std::string>();
    } else if (value.is_number_integer()) {
      text = std::to_string(value.get<int64_t>());
    } else if (value.is_number()) {
      // The shortest text that reads back as the same double (0.1, not 0.10000000000000001).
      const double number = value.get<double>();
      for (int precision = 1; precision <= 17; ++precision) {
        std::ostringstream stream;
        stream.precision(precision);
        stream << number;
        text = stream.str();
        if (std::stod(text) == number) break;
      }
    } else {
      Fail(source, ": flag '", flag, "' must be a string, number or boolean");
    }
    args.push_back("--" + flag);
    args.push_back(text);
  }
  return args;
}

ExperimentSpec ParseExperimentSpec(const json& j, const std::string& source, const fs::path& dir) {
  CheckKeys(j,
            {"schema", "schema_version", "name", "title", "paper_table", "protocols", "budgets",
             "datasets", "methods", "metrics", "sweep", "crowd_split"},
            source);
  Check(GetString(j, "schema", source, "", true) == "dnd.experiment", source,
        ": schema must be \"dnd.experiment\"");
  Check(j.contains("schema_version") && j.at("schema_version") == 1, source,
        ": schema_version must be 1");
  ExperimentSpec spec;
  spec.source = j;
  spec.name = CheckedName(j, source);
  spec.title = GetString(j, "title", source, spec.name);
  spec.paper_table = GetString(j, "paper_table", source, "");
  if (j.contains("protocols")) {
    Check(j.at("protocols").is_array() && !j.at("protocols").empty(), source,
          ": 'protocols' must be a non-empty array of names");
    for (const json& name : j.at("protocols")) {
      Check(name.is_string(), source, ": 'protocols' must hold names");
      ProtocolByName(name.get<std::string>());  // throws listing the names
      spec.protocols.push_back(name.get<std::string>());
    }
  } else {
    spec.protocols = {"dnd"};
  }
  Check(j.contains("budgets") && j.at("budgets").is_object(), source,
        ": 'budgets' must be an object {smoke, quick, full}");
  for (const auto& [name, budget] : j.at("budgets").items()) {
    Check(name == "smoke" || name == "quick" || name == "full", source, ": budget '", name,
          "' is not one of smoke, quick, full");
    spec.budgets[name] = ParseBudget(name, budget, source + ": budgets." + name);
  }
  for (const char* name : {"smoke", "quick", "full"}) {
    Check(spec.budgets.count(name) == 1, source, ": budgets.", name, " is missing");
  }
  Check(j.contains("datasets") && j.at("datasets").is_array() && !j.at("datasets").empty(), source,
        ": 'datasets' must be a non-empty array");
  std::set<std::string> names;
  for (size_t i = 0; i < j.at("datasets").size(); ++i) {
    spec.datasets.push_back(
        ParseDataset(j.at("datasets")[i], source + ": datasets[" + std::to_string(i) + "]", dir));
    Check(names.insert(spec.datasets.back().name).second, source, ": dataset '",
          spec.datasets.back().name, "' appears twice");
  }
  Check(j.contains("methods") && j.at("methods").is_array() && !j.at("methods").empty(), source,
        ": 'methods' must be a non-empty array");
  names.clear();
  for (size_t i = 0; i < j.at("methods").size(); ++i) {
    spec.methods.push_back(
        ParseMethod(j.at("methods")[i], source + ": methods[" + std::to_string(i) + "]", dir));
    Check(names.insert(spec.methods.back().name).second, source, ": method '",
          spec.methods.back().name, "' appears twice");
  }
  if (j.contains("sweep")) {
    spec.sweep = ParseSweep(j.at("sweep"), source + ": sweep");
    for (const ExperimentMethod& method : spec.methods) {
      Check(method.kind != "external", source, ": method '", method.name,
            "': a sweep cannot vary the input of an external method");
      Check(method.kind != "baseline" || !method.baseline.contains("sparse-variant"), source,
            ": method '", method.name, "': the sweep sets --sparse-variant");
    }
    for (const SweepPoint& point : spec.sweep.points) {
      for (const ExperimentDataset& dataset : spec.datasets) {
        bool declared = point.sparse_variant.empty() || dataset.kind == "split";
        for (const auto& variant : dataset.sparse_variants) {
          declared = declared || variant.first == point.sparse_variant;
        }
        Check(declared, source, ": sweep point '", point.name, "' uses sparse variant '",
              point.sparse_variant, "' that dataset '", dataset.name, "' does not declare");
      }
    }
    spec.methods = ExpandSweep(spec.methods, spec.sweep);
    names.clear();
    for (const ExperimentMethod& method : spec.methods) {
      Check(names.insert(method.name).second, source, ": the sweep makes method '", method.name,
            "' twice");
    }
  }
  if (j.contains("crowd_split")) {
    Check(j.at("crowd_split").is_number() && j.at("crowd_split").get<double>() > 0 &&
              j.at("crowd_split").get<double>() < 1,
          source, ": 'crowd_split' must be a share in (0, 1)");
    spec.crowd_split = j.at("crowd_split").get<double>();
  }
  for (const ExperimentMethod& method : spec.methods) {
    if (method.compare_to.empty()) continue;
    const ExperimentMethod* other = spec.FindMethod(method.compare_to);
    Check(other != nullptr && other != &method, source, ": method '", method.name,
          "': compare_to '", method.compare_to, "' is not another method of this file");
    Check(other->seeds == method.seeds, source, ": method '", method.name,
          "': compare_to needs the same seeds as '", other->name, "'");
  }
  std::set<std::string> known;
  for (const MetricField& field : MetricFields()) known.insert(field.name);
  if (j.contains("metrics")) {
    Check(j.at("metrics").is_array() && !j.at("metrics").empty(), source,
          ": 'metrics' must be a non-empty array");
    for (const json& metric : j.at("metrics")) {
      Check(metric.is_string() && known.count(metric.get<std::string>()) == 1, source,
            ": 'metrics' holds an unknown metric ", metric.dump());
      spec.metrics.push_back(metric.get<std::string>());
    }
  } else {
    spec.metrics = {"abs_rel", "sq_rel", "rmse_m", "rmse_log", "delta1", "delta2", "delta3"};
  }
  return spec;
}

std::map<std::string, std::string> ParseDataPaths(const std::string& text) {
  std::map<std::string, std::string> paths;
  for (const std::string& item : SplitAndTrim(text, ',')) {
    if (item.empty()) continue;
    const size_t eq = item.find('=');
    const size_t dot = item.find('.');
    Check(eq != std::string::npos && dot != std::string::npos && dot > 0 && dot + 1 < eq, "--data ",
          item, ": write DATASET.KEY=PATH (e.g. nyu.labelled=/data/nyu_depth_v2_labeled.mat)");
    Check(paths.emplace(item.substr(0, eq), item.substr(eq + 1)).second, "--data ",
          item.substr(0, eq), ": given twice");
  }
  return paths;
}

ExperimentSpec ReadExperimentSpec(const fs::path& path,
                                  const std::map<std::string, std::string>& data_paths) {
  json j;
  try {
    j = json::parse(ReadFileToString(path));
  } catch (const json::parse_error& e) {
    Fail(path.string(), ": not valid JSON: ", e.what());
  }
  for (const auto& [target, value] : data_paths) {
    const std::string dataset = target.substr(0, target.find('.'));
    const std::string key = target.substr(target.find('.') + 1);
    bool found = false;
    if (j.is_object() && j.contains("datasets") && j.at("datasets").is_array()) {
      for (json& entry : j.at("datasets")) {
        if (!entry.is_object() || entry.value("name", std::string()) != dataset) continue;
        entry[key] = value.empty() ? value : fs::absolute(value).lexically_normal().string();
        found = true;
      }
    }
    Check(found, "--data ", target, ": ", path.string(), " has no dataset '", dataset, "'");
  }
  ExperimentSpec spec =
      ParseExperimentSpec(j, path.string(), fs::absolute(path).parent_path().lexically_normal());
  spec.path = fs::absolute(path).lexically_normal();
  return spec;
}

fs::path ExperimentsDirectory() { return fs::path(DND_SOURCE_DIR) / "benchmark" / "experiments"; }

std::vector<std::string> ShippedExperimentNames() {
  std::vector<std::string> names;
  std::error_code error;
  for (const fs::directory_entry& entry : fs::directory_iterator(ExperimentsDirectory(), error)) {
    if (entry.path().extension() == ".json") names.push_back(entry.path().stem().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

fs::path ResolveExperimentFile(const std::string& name_or_file) {
  Check(!name_or_file.empty(), "dnd experiment run: give an experiment NAME or FILE");
  if (fs::is_regular_file(name_or_file)) return name_or_file;
  const fs::path shipped = ExperimentsDirectory() / (name_or_file + ".json");
  if (IsFileNameSafe(name_or_file) && fs::is_regular_file(shipped)) return shipped;
  std::string names;
  for (const std::string& name : ShippedExperimentNames()) {
    names += (names.empty() ? "" : ", ") + name;
  }
  Fail(name_or_file, ": no such experiment file, and not a shipped experiment (", names, " in ",
       ExperimentsDirectory().string(), ")");
}

}  // namespace dnd
