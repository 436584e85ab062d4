#include "ingest/nyu/nyu_mat.h"

#include <cmath>

#include <hdf5.h>
#include <matio.h>

#include "util/error.h"

namespace dnd {

namespace {

// Silences HDF5's own error printing (errors become dnd::Error messages instead).
void SilenceHdf5() {
  static const bool done = [] {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    return true;
  }();
  (void)done;
}

// Closes a dataspace on scope exit.
class H5Space {
 public:
  explicit H5Space(hid_t id) : id_(id) {}
  ~H5Space() {
    if (id_ >= 0) H5Sclose(id_);
  }
  H5Space(const H5Space&) = delete;
  H5Space& operator=(const H5Space&) = delete;
  hid_t get() const { return id_; }

 private:
  hid_t id_;
};

std::vector<hsize_t> DatasetDims(hid_t dataset) {
  H5Space space(H5Dget_space(dataset));
  const int rank = H5Sget_simple_extent_ndims(space.get());
  std::vector<hsize_t> dims(rank > 0 ? rank : 0);
  if (rank > 0) H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  return dims;
}

std::string DimsText(const std::vector<hsize_t>& dims) {
  std::string out;
  for (size_t k = 0; k < dims.size(); ++k) out += (k ? " x " : "") + std::to_string(dims[k]);
  return out.empty() ? "scalar" : out;
}

// Reads a MATLAB char array (uint16 code units) referenced by a dataset id.
std::string ReadMatlabString(hid_t dataset) {
  if (H5Aexists(dataset, "MATLAB_empty") > 0) return "";
  const std::vector<hsize_t> dims = DatasetDims(dataset);
  hsize_t count = 1;
  for (hsize_t d : dims) count *= d;
  std::vector<uint16_t> chars(count);
  if (count > 0 &&
      H5Dread(dataset, H5T_NATIVE_UINT16, H5S_ALL, H5S_ALL, H5P_DEFAULT, chars.data()) < 0) {
    return "";
  }
  std::string out;
  for (uint16_t c : chars) out += c < 128 ? static_cast<char>(c) : '?';
  return out;
}

}  // namespace

struct NyuLabeledFile::Handles {
  hid_t file = -1;
  hid_t images = -1;
  hid_t depths = -1;
  hid_t raw_depths = -1;
  hid_t labels = -1;
  hid_t instances = -1;
  ~Handles() {
    for (hid_t id : {images, depths, raw_depths, labels, instances}) {
      if (id >= 0) H5Dclose(id);
    }
    if (file >= 0) H5Fclose(file);
  }
};

NyuLabeledFile::NyuLabeledFile(const std::filesystem::path& path)
    : path_(path), handles_(std::make_unique<Handles>()) {
  SilenceHdf5();
  const std::string name = path.string();
  Check(std::filesystem::is_regular_file(path), name, ": no such file");
  if (H5Fis_hdf5(name.c_str()) <= 0) {
    Fail(name,
         ": not a MATLAB v7.3 (HDF5) file; the labelled NYUv2 set is "
         "nyu_depth_v2_labeled.mat");
  }
  handles_->file = H5Fopen(name.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  Check(handles_->file >= 0, name, ": cannot open as HDF5");
  auto open = [&](const char* variable, bool required) -> hid_t {
    if (H5Lexists(handles_->file, variable, H5P_DEFAULT) <= 0) {
      if (required) {
        Fail(name, ": variable '", variable,
             "' not found (expected images, depths, rawDepths, labels, names)");
      }
      return -1;
    }
    const hid_t id = H5Dopen2(handles_->file, variable, H5P_DEFAULT);
    Check(id >= 0, name, ": variable '", variable, "' is not an array");
    return id;
  };
  handles_->images = open("images", true);
  handles_->depths = open("depths", true);
  handles_->raw_depths = open("rawDepths", true);
  handles_->labels = open("labels", true);
  handles_->instances = open("instances", false);
  has_instances_ = handles_->instances >= 0;

  const std::vector<hsize_t> image_dims = DatasetDims(handles_->images);
  if (image_dims.size() != 4 || image_dims[1] != 3) {
    Fail(name, ": 'images' is ", DimsText(image_dims),
         ", expected N x 3 x W x H (MATLAB H x W x 3 x N, transposed by HDF5)");
  }
  num_frames_ = static_cast<int64_t>(image_dims[0]);
  width_ = static_cast<int>(image_dims[2]);
  height_ = static_cast<int>(image_dims[3]);
  auto check_3d = [&](hid_t id, const char* variable) {
    const std::vector<hsize_t> dims = DatasetDims(id);
    if (dims.size() != 3 || static_cast<int64_t>(dims[0]) != num_frames_ ||
        static_cast<int>(dims[1]) != width_ || static_cast<int>(dims[2]) != height_) {
      Fail(name, ": '", variable, "' is ", DimsText(dims), ", expected ", num_frames_, " x ",
           width_, " x ", height_, " like 'images'");
    }
  };
  check_3d(handles_->depths, "depths");
  check_3d(handles_->raw_depths, "rawDepths");
  check_3d(handles_->labels, "labels");
  if (has_instances_) check_3d(handles_->instances, "instances");

  // names: object references to MATLAB char arrays.
  if (H5Lexists(handles_->file, "names", H5P_DEFAULT) <= 0) {
    Fail(name, ": variable 'names' not found (expected images, depths, rawDepths, labels, names)");
  }
  const hid_t names_id = H5Dopen2(handles_->file, "names", H5P_DEFAULT);
  Check(names_id >= 0, name, ": 'names' is not an array");
  struct CloseDataset {
    hid_t id;
    ~CloseDataset() { H5Dclose(id); }
  } close_names{names_id};
  const hid_t type = H5Dget_type(names_id);
  const bool is_reference = H5Tget_class(type) == H5T_REFERENCE;
  H5Tclose(type);
  Check(is_reference, name, ": 'names' is not a cell array of object references");
  const std::vector<hsize_t> name_dims = DatasetDims(names_id);
  hsize_t count = 1;
  for (hsize_t d : name_dims) count *= d;
  std::vector<hobj_ref_t> refs(count);
  if (count > 0 &&
      H5Dread(names_id, H5T_STD_REF_OBJ, H5S_ALL, H5S_ALL, H5P_DEFAULT, refs.data()) < 0) {
    Fail(name, ": cannot read 'names'");
  }
  for (hsize_t k = 0; k < count; ++k) {
    const hid_t target = H5Rdereference2(names_id, H5P_DEFAULT, H5R_OBJECT, &refs[k]);
    if (target < 0) Fail(name, ": names{", k + 1, "} is a dangling reference");
    H5O_type_t object_type;
    H5Rget_obj_type2(names_id, H5R_OBJECT, &refs[k], &object_type);
    std::string text;
    if (object_type == H5O_TYPE_DATASET) text = ReadMatlabString(target);
    H5Oclose(target);
    names_.push_back(text);
  }
}

NyuLabeledFile::~NyuLabeledFile() = default;

int NyuLabeledFile::FindClass(const std::string& name) const {
  for (size_t k = 0; k < names_.size(); ++k) {
    if (names_[k] == name) return static_cast<int>(k + 1);
  }
  return -1;
}

namespace {

// Reads frame i of an (N, W, H) or (N, C, W, H) dataset as `mem_type` into `out`.
void ReadFrameSlab(hid_t dataset, hid_t mem_type, int64_t i, int64_t num_frames, int channels,
                   int width, int height, void* out, const std::string& where) {
  Check(i >= 0 && i < num_frames, where, ": frame ", i, " out of range (", num_frames, " frames)");
  H5Space file_space(H5Dget_space(dataset));
  const int rank = channels > 0 ? 4 : 3;
  std::vector<hsize_t> start(rank, 0), count;
  start[0] = static_cast<hsize_t>(i);
  if (channels > 0) {
    count = {1, static_cast<hsize_t>(channels), static_cast<hsize_t>(width),
             static_cast<hsize_t>(height)};
  } else {
    count = {1, static_cast<hsize_t>(width), static_cast<hsize_t>(height)};
  }
  H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(),
                      nullptr);
  H5Space mem_space(H5Screate_simple(rank, count.data(), nullptr));
  if (H5Dread(dataset, mem_type, mem_space.get(), file_space.get(), H5P_DEFAULT, out) < 0) {
    Fail(where, ": cannot read frame ", i);
  }
}

// Converts a transposed (x-major) plane to a row-major image.
template <typename T, typename U>
void Untranspose(const std::vector<U>& plane, int width, int height, int channel, Image<T>* out) {
  for (int x = 0; x < width; ++x) {
    const U* column = plane.data() + static_cast<size_t>(x) * height;
    for (int y = 0; y < height; ++y) out->at(x, y, channel) = static_cast<T>(column[y]);
  }
}

}  // namespace

RgbImage NyuLabeledFile::ReadImage(int64_t i) const {
  std::vector<uint8_t> buffer(static_cast<size_t>(3) * width_ * height_);
  ReadFrameSlab(handles_->images, H5T_NATIVE_UINT8, i, num_frames_, 3, width_, height_,
                buffer.data(), path_.string() + ": images");
  RgbImage out(width_, height_, 3);
  const size_t plane = static_cast<size_t>(width_) * height_;
  for (int c = 0; c < 3; ++c) {
    const std::vector<uint8_t> channel(buffer.begin() + c * plane,
                                       buffer.begin() + (c + 1) * plane);
    Untranspose(channel, width_, height_, c, &out);
  }
  return out;
}

namespace {

DepthMap ReadDepthVariable(hid_t dataset, int64_t i, int64_t n, int w, int h,
                           const std::string& where) {
  std::vector<float> buffer(static_cast<size_t>(w) * h);
  ReadFrameSlab(dataset, H5T_NATIVE_FLOAT, i, n, 0, w, h, buffer.data(), where);
  DepthMap out(w, h, 1);
  Untranspose(buffer, w, h, 0, &out);
  for (float& d : out.data) {
    if (!std::isfinite(d) || d < 0) d = 0;
  }
  return out;
}

}  // namespace

DepthMap NyuLabeledFile::ReadDepth(int64_t i) const {
  return ReadDepthVariable(handles_->depths, i, num_frames_, width_, height_,
                           path_.string() + ": depths");
}

DepthMap NyuLabeledFile::ReadRawDepth(int64_t i) const {
  return ReadDepthVariable(handles_->raw_depths, i, num_frames_, width_, height_,
                           path_.string() + ": rawDepths");
}

Image<uint16_t> NyuLabeledFile::ReadLabels(int64_t i) const {
  std::vector<uint16_t> buffer(static_cast<size_t>(width_) * height_);
  ReadFrameSlab(handles_->labels, H5T_NATIVE_UINT16, i, num_frames_, 0, width_, height_,
                buffer.data(), path_.string() + ": labels");
  Image<uint16_t> out(width_, height_, 1);
  Untranspose(buffer, width_, height_, 0, &out);
  return out;
}

Image<uint16_t> NyuLabeledFile::ReadInstances(int64_t i) const {
  Check(has_instances_, path_.string(), ": has no 'instances'");
  std::vector<uint16_t> buffer(static_cast<size_t>(width_) * height_);
  ReadFrameSlab(handles_->instances, H5T_NATIVE_UINT16, i, num_frames_, 0, width_, height_,
                buffer.data(), path_.string() + ": instances");
  Image<uint16_t> out(width_, height_, 1);
  Untranspose(buffer, width_, height_, 0, &out);
  return out;
}

InstanceMask NyuLabeledFile::ReadClassMask(int64_t i, int label) const {
  const Image<uint16_t> labels = ReadLabels(i);
  InstanceMask out(width_, height_, 1, 0);
  Image<uint16_t> instances;
  if (has_instances_) instances = ReadInstances(i);
  for (size_t p = 0; p < labels.data.size(); ++p) {
    if (label <= 0 || labels.data[p] != label) continue;
    const uint16_t instance = has_instances_ ? instances.data[p] : 0;
    out.data[p] = instance == 0 ? 1 : instance;
  }
  return out;
}

namespace {

std::vector<int64_t> ReadIndexVariable(mat_t* mat, const char* variable, const std::string& name) {
  matvar_t* var = Mat_VarRead(mat, variable);
  if (var == nullptr)
    Fail(name, ": variable '", variable, "' not found (expected trainNdxs, testNdxs)");
  struct Free {
    matvar_t* v;
    ~Free() { Mat_VarFree(v); }
  } free_var{var};
  if (var->isComplex || var->data == nullptr) Fail(name, ": '", variable, "' is not a real array");
  size_t count = 1;
  for (int k = 0; k < var->rank; ++k) count *= var->dims[k];
  std::vector<int64_t> out;
  out.reserve(count);
  for (size_t k = 0; k < count; ++k) {
    double value = 0;
    switch (var->class_type) {
      case MAT_C_DOUBLE:
        value = static_cast<const double*>(var->data)[k];
        break;
      case MAT_C_SINGLE:
        value = static_cast<const float*>(var->data)[k];
        break;
      case MAT_C_INT32:
        value = static_cast<const int32_t*>(var->data)[k];
        break;
      case MAT_C_UINT32:
        value = static_cast<const uint32_t*>(var->data)[k];
        break;
      case MAT_C_INT16:
        value = static_cast<const int16_t*>(var->data)[k];
        break;
      case MAT_C_UINT16:
        value = static_cast<const uint16_t*>(var->data)[k];
        break;
      case MAT_C_UINT8:
        value = static_cast<const uint8_t*>(var->data)[k];
        break;
      case MAT_C_INT64:
        value = static_cast<double>(static_cast<const int64_t*>(var->data)[k]);
        break;
      case MAT_C_UINT64:
        value = static_cast<double>(static_cast<const uint64_t*>(var->data)[k]);
        break;
      default:
        Fail(name, ": '", variable, "' is not a numeric array");
    }
    if (!(value >= 1) || value != std::floor(value)) {
      Fail(name, ": ", variable, "(", k + 1, ") = ", value, " is not a 1-based index");
    }
    out.push_back(static_cast<int64_t>(value) - 1);
  }
  return out;
}

}  // namespace

NyuSplits ReadNyuSplits(const std::filesystem::path& path) {
  const std::string name = path.string();
  Check(std::filesystem::is_regular_file(path), name, ": no such file");
  mat_t* mat = Mat_Open(name.c_str(), MAT_ACC_RDONLY);
  if (mat == nullptr) Fail(name, ": not a MATLAB file libmatio can read");
  struct Close {
    mat_t* m;
    ~Close() { Mat_Close(m); }
  } close{mat};
  NyuSplits splits;
  splits.train = ReadIndexVariable(mat, "trainNdxs", name);
  splits.test = ReadIndexVariable(mat, "testNdxs", name);
  return splits;
}

}  // namespace dnd
