#include "ingest/colmap/colmap_runner.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <map>
#include <regex>

#include "ingest/colmap/colmap_database.h"
#include "ingest/colmap/colmap_model.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/progress.h"
#include "util/string_util.h"

extern char** environ;

namespace dnd {

namespace fs = std::filesystem;

namespace {

std::string QuoteArg(const std::string& arg) {
  if (!arg.empty() && arg.find_first_of(" \t\"'\\$") == std::string::npos) return arg;
  std::string out = "'";
  for (char c : arg) {
    if (c == '\'') {
      out += "'\\''";
    } else {
      out += c;
    }
  }
  return out + "'";
}

std::string LastLines(const fs::path& path, size_t count) {
  if (!fs::exists(path)) return "(no log)";
  std::vector<std::string> lines = ReadLines(path);
  std::vector<std::string> kept;
  for (const std::string& line : lines) {
    if (!Trim(line).empty()) kept.push_back(line);
  }
  const size_t start = kept.size() > count ? kept.size() - count : 0;
  std::string out;
  for (size_t i = start; i < kept.size(); ++i) out += "\n    " + kept[i];
  return out.empty() ? "(empty log)" : out;
}

// Returns the last non-empty line of a log, trimmed, for a one-line error.
std::string LastLine(const fs::path& path) {
  if (!fs::exists(path)) return "no log written";
  const std::vector<std::string> lines = ReadLines(path);
  for (auto line = lines.rbegin(); line != lines.rend(); ++line) {
    if (!Trim(*line).empty()) return std::string(Trim(*line));
  }
  return "empty log";
}

// Runs argv with stdout and stderr appended to `log_path`; returns the exit status (127: not
// found).
int Spawn(const std::vector<std::string>& argv, const fs::path& log_path) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log_path.c_str(),
                                   O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  const int spawned = posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) return 127;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return 126;
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return 1;
}

}  // namespace

void ColmapRunnerOptions::Check() const {
  dnd::Check(matcher == "sequential" || matcher == "exhaustive" || matcher == "spatial",
             "--matcher must be sequential, exhaustive or spatial, got '", matcher, "'");
  dnd::Check(max_num_features >= 64 && max_num_features <= 65536,
             "--max-features must be in [64, 65536]");
  dnd::Check(max_image_size >= 0, "--colmap-max-image-size must be >= 0");
  dnd::Check(first_octave >= -1 && first_octave <= 4, "--sift-first-octave must be in [-1, 4]");
  dnd::Check(sequential_overlap >= 1 && sequential_overlap <= 100,
             "--sequential-overlap must be in [1, 100]");
  dnd::Check(spatial_max_neighbors >= 1, "spatial matching needs at least one neighbour");
  dnd::Check(num_threads >= 1 && num_threads <= 256, "--threads must be in [1, 256]");
}

ColmapInfo ProbeColmap(const std::string& binary) {
  ColmapInfo info;
  info.binary = binary;
  const fs::path log = TemporarySiblingPath(fs::temp_directory_path() / "dnd_colmap_probe.log");
  const int status = Spawn({binary, "-h"}, log);
  const std::vector<std::string> lines =
      fs::exists(log) ? ReadLines(log) : std::vector<std::string>();
  std::error_code ignored;
  fs::remove(log, ignored);
  if (status == 127) {
    Fail("COLMAP not found: cannot run '", binary,
         "' (install COLMAP or pass --colmap-binary PATH; --colmap-model DIR reuses a model)");
  }
  std::string text;
  for (size_t i = 0; i < lines.size() && i < 3; ++i) text += std::string(Trim(lines[i])) + " ";
  const std::smatch match = [&] {
    std::smatch m;
    std::regex_search(text, m, std::regex(R"(COLMAP\s+([0-9][0-9A-Za-z.\-]*))"));
    return m;
  }();
  if (match.empty()) Fail("'", binary, " -h' does not look like COLMAP: ", text);
  info.version = match[1].str();
  info.banner = std::string(Trim(text));
  info.has_cuda = text.find("with CUDA") != std::string::npos;
  return info;
}

void RunColmapStep(const std::string& binary, const std::vector<std::string>& args,
                   const fs::path& log_path, bool verbose,
                   std::vector<std::string>* command_lines) {
  std::vector<std::string> argv = {binary};
  argv.insert(argv.end(), args.begin(), args.end());
  std::vector<std::string> quoted;
  for (const std::string& a : argv) quoted.push_back(QuoteArg(a));
  const std::string command_line = Join(quoted, " ");
  if (command_lines != nullptr) command_lines->push_back(command_line);
  CreateDirectories(log_path.parent_path());
  // The log starts with the command line, so that a failure's one error line can point to it.
  WriteFileAtomic(log_path, "$ " + command_line + "\n");
  const int status = Spawn(argv, log_path);
  if (verbose)
    std::fprintf(stderr, "%s\n%s\n", command_line.c_str(), LastLines(log_path, 20).c_str());
  if (status == 127) Fail("COLMAP not found: cannot run '", binary, "'");
  if (status != 0) {
    Fail("COLMAP step '", args.empty() ? "" : args[0], "' failed with exit status ", status, ": ",
         LastLine(log_path), " (command and full output: ", log_path.string(), ")");
  }
}

ColmapRunResult BuildMetricModel(const fs::path& image_dir, const std::vector<Camera>& cameras,
                                 const std::vector<ColmapInputImage>& images,
                                 const fs::path& workspace, const ColmapRunnerOptions& options) {
  options.Check();
  Check(!images.empty(), "COLMAP: no images to build a model from");
  for (const Camera& camera : cameras) {
    Check(camera.IsPinhole(), "COLMAP: cameras must be undistorted pinhole cameras, got ",
          CameraModelName(camera.model));
  }
  const auto start = std::chrono::steady_clock::now();
  ColmapRunResult result;
  result.info = ProbeColmap(options.binary);
  std::error_code ignored;
  fs::remove_all(workspace, ignored);
  CreateDirectories(workspace / "logs");
  const fs::path database = workspace / "database.db";
  const fs::path logs = workspace / "logs";

  std::string list;
  for (const ColmapInputImage& image : images) {
    Check(image.camera_index >= 0 && image.camera_index < static_cast<int>(cameras.size()),
          "COLMAP: image ", image.name, " has no camera");
    list += image.name + "\n";
  }
  WriteFileAtomic(workspace / "image_list.txt", list);
  const std::string threads = std::to_string(options.num_threads);
  Progress progress("colmap steps", 3);

  std::vector<std::string> extract = {"feature_extractor",
                                      "--database_path",
                                      database.string(),
                                      "--image_path",
                                      image_dir.string(),
                                      "--image_list_path",
                                      (workspace / "image_list.txt").string(),
                                      "--ImageReader.camera_model",
                                      "PINHOLE",
                                      "--ImageReader.single_camera",
                                      "0",
                                      "--SiftExtraction.use_gpu",
                                      "0",
                                      "--SiftExtraction.num_threads",
                                      threads,
                                      "--SiftExtraction.max_num_features",
                                      std::to_string(options.max_num_features)};
  extract.insert(extract.end(),
                 {"--SiftExtraction.first_octave", std::to_string(options.first_octave)});
  if (options.max_image_size > 0) {
    extract.insert(extract.end(),
                   {"--SiftExtraction.max_image_size", std::to_string(options.max_image_size)});
  }
  RunColmapStep(options.binary, extract, logs / "feature_extractor.log", options.verbose,
                &result.command_lines);
  progress.Advance();

  // Replace the cameras COLMAP guessed by the known ones; give every image its camera and its
  // known centre as a position prior (for spatial matching).
  const std::map<std::string, int64_t> image_ids = ReadColmapImageIds(database);
  for (const ColmapInputImage& image : images) {
    if (image_ids.count(image.name) == 0) {
      Fail("COLMAP feature_extractor did not register image ", image.name, ": ",
           LastLine(logs / "feature_extractor.log"), " (see ",
           (logs / "feature_extractor.log").string(), ")");
    }
  }
  WriteColmapCamerasAndPriors(database, cameras, images);

  std::vector<std::string> match = {"--database_path",
                                    database.string(),
                                    "--SiftMatching.use_gpu",
                                    "0",
                                    "--SiftMatching.num_threads",
                                    threads};
  std::string matcher_step;
  if (options.matcher == "sequential") {
    matcher_step = "sequential_matcher";
    match.insert(match.end(),
                 {"--SequentialMatching.overlap", std::to_string(options.sequential_overlap),
                  "--SequentialMatching.quadratic_overlap", "0",
                  "--SequentialMatching.loop_detection", "0"});
  } else if (options.matcher == "exhaustive") {
    matcher_step = "exhaustive_matcher";
  } else {
    matcher_step = "spatial_matcher";
    match.insert(match.end(),
                 {"--SpatialMatching.is_gps", "0", "--SpatialMatching.ignore_z",
                  options.spatial_ignore_z ? "1" : "0", "--SpatialMatching.max_num_neighbors",
                  std::to_string(options.spatial_max_neighbors)});
  }
  match.insert(match.begin(), matcher_step);
  RunColmapStep(options.binary, match, logs / (matcher_step + ".log"), options.verbose,
                &result.command_lines);
  progress.Advance();

  // The input model: known cameras and poses with the database's ids, no points.
  ColmapModel input;
  for (size_t i = 0; i < cameras.size(); ++i) input.cameras[i + 1] = cameras[i].PinholePart();
  for (const ColmapInputImage& image : images) {
    ColmapImage entry;
    entry.image_id = image_ids.at(image.name);
    entry.camera_id = image.camera_index + 1;
    entry.name = image.name;
    entry.cam_from_world = image.cam_from_world;
    input.images[entry.image_id] = entry;
  }
  WriteColmapModelText(input, workspace / "input_model");
  CreateDirectories(workspace / "sparse");
  RunColmapStep(options.binary,
                {"point_triangulator", "--database_path", database.string(), "--image_path",
                 image_dir.string(), "--input_path", (workspace / "input_model").string(),
                 "--output_path", (workspace / "sparse").string(), "--clear_points", "1",
                 "--Mapper.ba_refine_focal_length", "0", "--Mapper.ba_refine_principal_point", "0",
                 "--Mapper.ba_refine_extra_params", "0", "--Mapper.num_threads", threads},
                logs / "point_triangulator.log", options.verbose, &result.command_lines);
  progress.Advance();
  progress.Finish();
  result.model_dir = workspace / "sparse";
  const ColmapModel model = ReadColmapModel(result.model_dir);
  result.num_points = static_cast<int64_t>(model.points3d.size());
  result.num_images = static_cast<int64_t>(model.images.size());
  if (result.info.has_cuda) {
    result.notes.push_back(
        "COLMAP has CUDA, but this build does not run dense MVS yet: the model is SfM only");
  } else {
    result.notes.push_back("SfM only: the COLMAP found (" + result.info.banner +
                           ") has no CUDA, so dense MVS (patch_match_stereo) was not run");
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace dnd
