#include "reports/point_cloud.h"

#include <algorithm>
#include <cmath>

#include <vtkCallbackCommand.h>
#include <vtkCellArray.h>
#include <vtkFloatArray.h>
#include <vtkIdTypeArray.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkUnsignedCharArray.h>
#include <vtkXMLPolyDataReader.h>
#include <vtkXMLPolyDataWriter.h>

#include "reports/point_cloud_vtk.h"
#include "util/error.h"
#include "util/file_util.h"

namespace dnd {

VtkErrorCapture::VtkErrorCapture(vtkObject* object) : object_(object) {
  vtkNew<vtkCallbackCommand> callback;
  callback->SetClientData(this);
  callback->SetCallback([](vtkObject*, unsigned long, void* client, void* call) {
    auto* self = static_cast<VtkErrorCapture*>(client);
    if (!self->error_.empty() || call == nullptr) return;
    std::string message = static_cast<const char*>(call);
    for (char& c : message) {
      if (c == '\n' || c == '\r') c = ' ';
    }
    while (!message.empty() && message.back() == ' ') message.pop_back();
    self->error_ = message.empty() ? "unknown VTK error" : message;
  });
  tag_ = object_->AddObserver(vtkCommand::ErrorEvent, callback);
}

VtkErrorCapture::~VtkErrorCapture() { object_->RemoveObserver(tag_); }

int PointStrideForBudget(int width, int height, int64_t max_points) {
  if (max_points <= 0) return 1;
  int stride = 1;
  auto kept = [&](int s) {
    return int64_t{(width + s - 1) / s} * int64_t{(height + s - 1) / s};
  };
  while (kept(stride) > max_points && stride < std::max(width, height)) ++stride;
  return stride;
}

PointCloud BackProjectDepth(const DepthMap& depth, const RgbImage& rgb, const Camera& camera,
                            int stride) {
  Check(stride >= 1, "point cloud: stride must be >= 1");
  PointCloud cloud;
  if (depth.empty()) return cloud;
  const Camera cam = (camera.width == depth.width && camera.height == depth.height)
                         ? camera
                         : camera.Rescaled(depth.width, depth.height);
  const bool has_rgb = rgb.width == depth.width && rgb.height == depth.height && rgb.channels == 3;
  const bool pinhole = cam.IsPinhole();
  const double fx = cam.FocalX(), fy = cam.FocalY(), cx = cam.PrincipalX(), cy = cam.PrincipalY();
  for (int y = 0; y < depth.height; y += stride) {
    for (int x = 0; x < depth.width; x += stride) {
      const float z = depth.at(x, y);
      if (!(z > 0) || !std::isfinite(z)) continue;
      const Eigen::Vector2d pixel(x + 0.5, y + 0.5);
      const Eigen::Vector2d ray = pinhole ? Eigen::Vector2d((pixel.x() - cx) / fx,
                                                            (pixel.y() - cy) / fy)
                                          : cam.CamFromImg(pixel);
      cloud.points_in_cam_m.push_back(
          {static_cast<float>(ray.x() * z), static_cast<float>(ray.y() * z), z});
      if (has_rgb) {
        cloud.colors.push_back({rgb.at(x, y, 0), rgb.at(x, y, 1), rgb.at(x, y, 2)});
      } else {
        cloud.colors.push_back({160, 160, 160});
      }
    }
  }
  return cloud;
}

vtkSmartPointer<vtkPolyData> PointCloudToPolyData(const PointCloud& cloud) {
  const vtkIdType n = static_cast<vtkIdType>(cloud.size());
  vtkNew<vtkFloatArray> coordinates;
  coordinates->SetNumberOfComponents(3);
  coordinates->SetNumberOfTuples(n);
  vtkNew<vtkUnsignedCharArray> colors;
  colors->SetName("rgb");
  colors->SetNumberOfComponents(3);
  colors->SetNumberOfTuples(n);
  vtkNew<vtkIdTypeArray> offsets, connectivity;
  offsets->SetNumberOfValues(n + 1);
  connectivity->SetNumberOfValues(n);
  for (vtkIdType i = 0; i < n; ++i) {
    const auto& p = cloud.points_in_cam_m[static_cast<size_t>(i)];
    const auto& c = cloud.colors.size() == cloud.size() ? cloud.colors[static_cast<size_t>(i)]
                                                        : std::array<uint8_t, 3>{160, 160, 160};
    for (int k = 0; k < 3; ++k) {
      coordinates->SetTypedComponent(i, k, p[static_cast<size_t>(k)]);
      colors->SetTypedComponent(i, k, c[static_cast<size_t>(k)]);
    }
    offsets->SetValue(i, i);
    connectivity->SetValue(i, i);
  }
  offsets->SetValue(n, n);
  vtkNew<vtkPoints> points;
  points->SetData(coordinates);
  vtkNew<vtkCellArray> vertices;
  vertices->SetData(offsets, connectivity);
  auto poly = vtkSmartPointer<vtkPolyData>::New();
  poly->SetPoints(points);
  poly->SetVerts(vertices);
  poly->GetPointData()->SetScalars(colors);
  return poly;
}

void WritePointCloudVtp(const PointCloud& cloud, const std::filesystem::path& path) {
  const vtkSmartPointer<vtkPolyData> poly = PointCloudToPolyData(cloud);
  WriteViaTemporary(path, [&](const std::filesystem::path& tmp) {
    vtkNew<vtkXMLPolyDataWriter> writer;
    writer->SetFileName(tmp.string().c_str());
    writer->SetInputData(poly);
    writer->SetDataModeToAppended();
    writer->EncodeAppendedDataOff();
    writer->SetCompressorTypeToZLib();
    const VtkErrorCapture errors(writer);
    Check(writer->Write() == 1 && errors.error().empty(), path.string(),
          ": VTK could not write the point cloud ", errors.error());
  });
}

PointCloud ReadPointCloudVtp(const std::filesystem::path& path) {
  Check(std::filesystem::is_regular_file(path), path.string(), ": no such file");
  vtkNew<vtkXMLPolyDataReader> reader;
  reader->SetFileName(path.string().c_str());
  const VtkErrorCapture errors(reader);
  reader->Update();
  vtkPolyData* poly = reader->GetOutput();
  Check(errors.error().empty() && reader->GetErrorCode() == 0 && poly != nullptr, path.string(),
        ": VTK could not read the point cloud ", errors.error());
  PointCloud cloud;
  const vtkIdType n = poly->GetNumberOfPoints();
  vtkDataArray* colors = poly->GetPointData()->GetArray("rgb");
  for (vtkIdType i = 0; i < n; ++i) {
    double p[3];
    poly->GetPoint(i, p);
    cloud.points_in_cam_m.push_back(
        {static_cast<float>(p[0]), static_cast<float>(p[1]), static_cast<float>(p[2])});
    if (colors != nullptr && colors->GetNumberOfComponents() == 3) {
      cloud.colors.push_back({static_cast<uint8_t>(colors->GetComponent(i, 0)),
                              static_cast<uint8_t>(colors->GetComponent(i, 1)),
                              static_cast<uint8_t>(colors->GetComponent(i, 2))});
    }
  }
  return cloud;
}

}  // namespace dnd
