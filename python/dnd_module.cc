// The `dnd` Python module (pybind11): splits, depth files and evaluation from Python, without
// writing prediction files. Built into build/python/; see README.md ("Python").
//
//   dnd.read_split(path)                      -> {"dir", "hash", "info", "frames": [dict]}
//   dnd.read_depth(path, format="auto", ...)  -> float32 (H, W) NumPy array (metres, 0 = none)
//   dnd.write_depth(path, array, format="auto", scale=0)
//   dnd.evaluate(split, predictions, protocol="dnd", kind="metric_depth", ...) -> RESULT.json dict
//   dnd.Evaluator(split, protocol="dnd", ...) with .add(frame_id, pred) and .result()
//   dnd.GroundTruth(split, threads=0)         a split's test ground truth and masks, decoded
//                                             once; pass it as `split` to the two above
//   dnd.Error                                 every bad input, with the CLI's one-line message
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <map>
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include "core/split.h"
#include "core_io/depth_io.h"
#include "metrics/evaluate.h"
#include "metrics/prediction.h"
#include "metrics/protocol.h"
#include "util/error.h"

namespace py = pybind11;

namespace dnd {
namespace {

using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;

// Converts JSON to Python objects through the json module (exact for doubles: both sides
// round-trip 17 significant digits).
py::object JsonToPython(const nlohmann::json& json) {
  return py::module_::import("json").attr("loads")(json.dump());
}

// Returns a (H, W) float32 array that owns `depth`'s buffer (no copy).
py::array DepthToArray(DepthMap depth) {
  auto* owned = new DepthMap(std::move(depth));
  py::capsule free_when_done(owned, [](void* p) { delete static_cast<DepthMap*>(p); });
  return py::array_t<float>(
      {static_cast<py::ssize_t>(owned->height), static_cast<py::ssize_t>(owned->width)},
      owned->data.data(), free_when_done);
}

// Returns `object` as a C-contiguous float32 array (converted when it is not one); `what`
// names the array in the error for anything not 2-D.
FloatArray ToFloatArray(const py::handle& object, const std::string& what) {
  FloatArray array;
  try {
    array = py::cast<FloatArray>(object);
  } catch (const py::cast_error&) {
    Fail(what, ": cannot convert a ", py::str(py::type::of(object)).cast<std::string>(),
         " to a float32 array");
  }
  if (array.ndim() != 2) {
    std::string shape;
    for (py::ssize_t i = 0; i < array.ndim(); ++i) {
      shape += (i ? ", " : "") + std::to_string(array.shape(i));
    }
    Fail(what, ": prediction must be a 2-D (H, W) array, got shape (", shape, ")");
  }
  return array;
}

// Copies (H, W) float32 values at `data` into a DepthMap (needs no GIL).
DepthMap CopyToDepth(const float* data, py::ssize_t height, py::ssize_t width) {
  DepthMap depth;  // filled by one copy (constructing it at its size would zero it first)
  depth.width = static_cast<int>(width);
  depth.height = static_cast<int>(height);
  depth.data.assign(data, data + height * width);
  return depth;
}

// Copies a 2-D array (anything NumPy converts to float32) into a DepthMap; `what` names the
// array in the error for any other shape.
DepthMap ArrayToDepth(const py::handle& object, const std::string& what) {
  const FloatArray array = ToFloatArray(object, what);
  return CopyToDepth(array.data(), array.shape(0), array.shape(1));
}

// The options every evaluation call shares, as `dnd eval`'s defaults.
EvaluateOptions MakeOptions(const std::string& protocol, const std::string& name,
                            bool allow_missing, int bootstrap, uint64_t seed, int threads,
                            const std::string& resize, const std::vector<double>& depth_bins) {
  EvaluateOptions options;
  options.protocol = ProtocolByName(protocol);
  if (!resize.empty()) options.protocol.resize = resize;
  options.method_name = name;
  options.allow_missing = allow_missing;
  options.bootstrap.samples = bootstrap;
  options.bootstrap.seed = seed;
  options.threads = threads;
  options.depth_bin_edges_m = depth_bins;
  options.Check();
  return options;
}

// Ground truth decoded once (dnd.GroundTruth), shared by the evaluations that use it.
// (Not const: pybind11's holder is shared_ptr<EvalGroundTruth>; Python gets no mutator.)
using GroundTruthPtr = std::shared_ptr<EvalGroundTruth>;
// What evaluate() and Evaluator take as `split`: a dnd.GroundTruth or a split folder.
using SplitArg = std::variant<GroundTruthPtr, std::string>;

// Reads a split's test ground truth and masks with the GIL released.
GroundTruthPtr ReadGroundTruth(const std::string& split_dir, int threads) {
  py::gil_scoped_release release;
  return std::make_shared<EvalGroundTruth>(EvalGroundTruth::Read(ReadSplit(split_dir), threads));
}

// Evaluation inside a training loop: predictions are added by frame id (copied), result()
// evaluates them against the split read once at construction, and against its ground truth
// decoded once when constructed from a dnd.GroundTruth (else read from the files each time).
class Evaluator {
 public:
  Evaluator(const SplitArg& split, EvaluateOptions options, PredictionKind kind)
      : options_(std::move(options)), kind_(kind) {
    if (const auto* ground_truth = std::get_if<GroundTruthPtr>(&split)) {
      ground_truth_ = *ground_truth;
    } else {
      split_ = ReadSplit(std::get<std::string>(split));
    }
  }

  // Adds (or replaces) the prediction of `frame_id`; throws for ids the split lacks.
  void Add(const std::string& frame_id, const py::handle& pred) {
    CheckFrame(frame_id);
    predictions_[frame_id] = ArrayToDepth(pred, "frame " + frame_id);
  }

  // Evaluates `predictions` {frame_id: array} without copying them first (each is copied
  // when its frame is evaluated, on the evaluation's threads); the added ones are ignored.
  py::object EvaluateDict(const py::dict& predictions) const {
    // The arrays (converted where they were not float32) stay referenced here while the
    // evaluation reads them without the GIL.
    std::vector<FloatArray> arrays;
    struct View {
      const float* data;
      py::ssize_t height, width;
    };
    std::map<std::string, View> views;
    std::vector<std::string> ids;
    for (const auto& [key, value] : predictions) {
      const std::string id = py::str(key).cast<std::string>();
      CheckFrame(id);
      arrays.push_back(ToFloatArray(value, "frame " + id));
      views[id] = {arrays.back().data(), arrays.back().shape(0), arrays.back().shape(1)};
      ids.push_back(id);
    }
    return EvaluateSource(PredictionSource::FromLoader(
        Info(), ids, [&views](const std::string& id) {
          const View& view = views.at(id);
          return CopyToDepth(view.data, view.height, view.width);
        }));
  }

  // Evaluates the added predictions (kept: more may be added and result() called again).
  py::object Result() const {
    return EvaluateSource(PredictionSource::FromMemory(Info(), predictions_));
  }

  // Forgets the added predictions.
  void Clear() { predictions_.clear(); }
  // Returns how many predictions were added.
  size_t Size() const { return predictions_.size(); }

 private:
  const Split& GetSplit() const { return ground_truth_ ? ground_truth_->split : split_; }

  // Throws for an id the split lacks.
  void CheckFrame(const std::string& frame_id) const {
    if (GetSplit().FindFrame(frame_id) < 0) {
      Fail(GetSplit().dir.string(), ": frame '", frame_id, "' is not in the split");
    }
  }

  PredictionInfo Info() const {
    PredictionInfo info;
    info.kind = kind_;
    return info;
  }

  // Evaluates `source` with the GIL released; returns the RESULT.json dict.
  py::object EvaluateSource(const PredictionSource& source) const {
    EvaluationResult result;
    {
      py::gil_scoped_release release;
      result = ground_truth_ ? Evaluate(*ground_truth_, source, options_)
                             : Evaluate(split_, source, options_);
    }
    return JsonToPython(ResultToJson(result));
  }

  GroundTruthPtr ground_truth_;
  Split split_;  // when ground_truth_ is null
  EvaluateOptions options_;
  PredictionKind kind_;
  std::map<std::string, DepthMap> predictions_;
};

Evaluator MakeEvaluator(const SplitArg& split, const std::string& protocol,
                        const std::string& kind, const std::string& name, bool allow_missing,
                        int bootstrap, uint64_t seed, int threads, const std::string& resize,
                        const std::vector<double>& depth_bins) {
  return Evaluator(
      split,
      MakeOptions(protocol, name, allow_missing, bootstrap, seed, threads, resize, depth_bins),
      PredictionKindFromName(kind, "kind"));
}

}  // namespace
}  // namespace dnd

PYBIND11_MODULE(dnd, m) {
  using namespace dnd;
  m.doc() = "dnd: splits, depth files and evaluation (the same RESULT.json as `dnd eval`).";
  py::register_exception<Error>(m, "Error");

  m.def(
      "read_split",
      [](const std::string& path) {
        const Split split = ReadSplit(path);
        py::dict out;
        out["dir"] = split.dir.string();
        out["hash"] = SplitHash(split.dir);
        out["info"] = JsonToPython(SplitInfoToJson(split.info));
        py::list frames;
        for (const FrameRecord& frame : split.frames) {
          frames.append(JsonToPython(FrameRecordToJson(frame)));
        }
        out["frames"] = frames;
        return out;
      },
      py::arg("path"),
      "Reads a split folder: {'dir', 'hash' (SplitHash), 'info' (split.json), 'frames' (one "
      "dict per frames.jsonl line)}.");

  m.def(
      "read_depth",
      [](const std::string& path, const std::string& format, double scale, int width, int height) {
        DepthEncoding encoding;
        encoding.format = format;
        encoding.scale = scale;
        return DepthToArray(ReadDepth(path, encoding, width, height));
      },
      py::arg("path"), py::arg("format") = "auto", py::arg("scale") = 0.0, py::arg("width") = 0,
      py::arg("height") = 0,
      "Reads a depth file (tiff, exr, png16 with scale, npy, kapture_depth with width and "
      "height) as a float32 (H, W) array in metres (0 = no value), without copying.");

  m.def(
      "write_depth",
      [](const std::string& path, const py::handle& array, const std::string& format,
         double scale) {
        DepthEncoding encoding;
        encoding.format = format == "auto" ? DepthFormatFromPath(path) : format;
        encoding.scale = scale;
        WriteDepth(path, ArrayToDepth(array, path), encoding);
      },
      py::arg("path"), py::arg("array"), py::arg("format") = "auto", py::arg("scale") = 0.0,
      "Writes a 2-D array (metres) as a depth file atomically; format auto takes it from the "
      "extension.");

  py::class_<EvalGroundTruth, std::shared_ptr<EvalGroundTruth>>(
      m, "GroundTruth",
      "A split's test ground truth and masks, read and decoded once; pass it as `split` to "
      "evaluate() or Evaluator() to evaluate against it from memory (the same result).")
      .def(py::init(&ReadGroundTruth), py::arg("split"), py::arg("threads") = 0,
           "Reads the split and decodes its test frames' ground truth and masks on `threads` "
           "threads (0: all cores).")
      .def_property_readonly(
          "dir", [](const EvalGroundTruth& gt) { return gt.split.dir.string(); },
          "The split folder.")
      .def_property_readonly(
          "hash", [](const EvalGroundTruth& gt) { return gt.split_hash; },
          "SplitHash of the split when it was read.")
      .def("__len__", &EvalGroundTruth::NumFrames,
           "The number of test frames whose ground truth is held.");

  const std::vector<double> default_bins = EvaluateOptions().depth_bin_edges_m;
  m.def(
      "evaluate",
      [](const SplitArg& split, const py::dict& predictions, const std::string& protocol,
         const std::string& kind, const std::string& name, bool allow_missing, int bootstrap,
         uint64_t seed, int threads, const std::string& resize,
         const std::vector<double>& depth_bins) {
        return MakeEvaluator(split, protocol, kind, name, allow_missing, bootstrap, seed,
                             threads, resize, depth_bins)
            .EvaluateDict(predictions);
      },
      py::arg("split"), py::arg("predictions"), py::arg("protocol") = "dnd",
      py::arg("kind") = "metric_depth", py::arg("name") = "python",
      py::arg("allow_missing") = false, py::arg("bootstrap") = 1000, py::arg("seed") = 0,
      py::arg("threads") = 0, py::arg("resize") = "", py::arg("depth_bins") = default_bins,
      "Evaluates predictions {frame_id: (H, W) array} on the test frames of `split` (a folder, "
      "or a dnd.GroundTruth to skip reading the ground truth again); returns the RESULT.json "
      "dict of `dnd eval` (same defaults; resize '' keeps the protocol's).");

  py::class_<Evaluator>(m, "Evaluator",
                        "Collects predictions by frame id and evaluates them with result().")
      .def(py::init(&MakeEvaluator), py::arg("split"), py::arg("protocol") = "dnd",
           py::arg("kind") = "metric_depth", py::arg("name") = "python",
           py::arg("allow_missing") = false, py::arg("bootstrap") = 1000, py::arg("seed") = 0,
           py::arg("threads") = 0, py::arg("resize") = "", py::arg("depth_bins") = default_bins)
      .def("add", &Evaluator::Add, py::arg("frame_id"), py::arg("pred"),
           "Adds (copies) the (H, W) prediction of a frame of the split.")
      .def("result", &Evaluator::Result,
           "Evaluates the added predictions; returns the RESULT.json dict.")
      .def("clear", &Evaluator::Clear, "Forgets the added predictions.")
      .def("__len__", &Evaluator::Size);
}
