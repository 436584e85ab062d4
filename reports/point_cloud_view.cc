#include "reports/point_cloud_view.h"

#include <algorithm>
#include <cmath>

#include <vtkActor.h>
#include <vtkCamera.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkUnsignedCharArray.h>
#include <vtkWindowToImageFilter.h>

#include "core_io/image_io.h"
#include "reports/point_cloud_vtk.h"
#include "util/error.h"
#include "util/file_util.h"

namespace dnd {

namespace fs = std::filesystem;

void PointCloudViewOptions::Check() const {
  dnd::Check(view_width >= 16 && view_width <= 4096, "report: 3D view width must be in [16, 4096]");
  dnd::Check(max_points >= 1, "report: 3D views need max_points >= 1");
  dnd::Check(behind_fraction >= 0 && above_fraction >= 0 && point_size_px >= 1,
             "report: 3D viewpoint fractions must be >= 0 and the point size >= 1");
}

struct PointCloudPairRenderer::Impl {
  PointCloudViewOptions options;
  vtkNew<vtkRenderWindow> window;
  vtkNew<vtkRenderer> renderers[2];
  vtkNew<vtkCamera> camera;
};

PointCloudPairRenderer::PointCloudPairRenderer(const RenderDisplay& display,
                                               const PointCloudViewOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Check(display.ok(), "3D views: no display: ", display.why_not());
  impl_->options = options;
  vtkRenderWindow* window = impl_->window;
  window->SetDisplayId(display.x_display());
  window->SetOffScreenRendering(1);
  window->SetShowWindow(false);
  window->SetMultiSamples(0);
  for (int k = 0; k < 2; ++k) {
    vtkRenderer* renderer = impl_->renderers[k];
    renderer->SetViewport(0.5 * k, 0, 0.5 * (k + 1), 1);
    renderer->SetBackground(kViewBackground[0] / 255.0, kViewBackground[1] / 255.0,
                            kViewBackground[2] / 255.0);
    renderer->SetActiveCamera(impl_->camera);
    window->AddRenderer(renderer);
  }
}

PointCloudPairRenderer::~PointCloudPairRenderer() = default;

RgbImage PointCloudPairRenderer::Render(const PointCloud& left, const PointCloud& right,
                                        const Camera& camera, double target_depth_m) {
  const PointCloudViewOptions& options = impl_->options;
  const int view_height = std::max(
      16, static_cast<int>(std::lround(options.view_width * static_cast<double>(camera.height) /
                                        std::max(1, camera.width))));
  const int width = 2 * options.view_width;
  vtkRenderWindow* window = impl_->window;
  window->SetSize(width, view_height);
  // The camera frame of dnd (x right, y down, z forward) is VTK's world frame.
  const double d = target_depth_m > 0 ? target_depth_m : 1.0;
  vtkCamera* view = impl_->camera;
  view->SetPosition(0, -options.above_fraction * d, -options.behind_fraction * d);
  view->SetFocalPoint(0, 0, d);
  view->SetViewUp(0, -1, 0);
  view->OrthogonalizeViewUp();
  const double fy = camera.FocalY() > 0 ? camera.FocalY() : camera.height;
  view->SetViewAngle(2.0 * std::atan(0.5 * camera.height / fy) * 180.0 / M_PI);
  float far_m = static_cast<float>(d);
  for (const PointCloud* cloud : {&left, &right}) {
    for (const auto& p : cloud->points_in_cam_m) far_m = std::max(far_m, p[2]);
  }
  view->SetClippingRange(0.01 * d, 2.0 * far_m + (1.0 + options.behind_fraction) * d);
  const PointCloud* clouds[2] = {&left, &right};
  for (int k = 0; k < 2; ++k) {
    vtkRenderer* renderer = impl_->renderers[k];
    renderer->RemoveAllViewProps();
    vtkNew<vtkPolyDataMapper> mapper;
    mapper->SetInputData(PointCloudToPolyData(*clouds[k]));
    mapper->SetColorModeToDirectScalars();
    mapper->ScalarVisibilityOn();
    vtkNew<vtkActor> actor;
    actor->SetMapper(mapper);
    actor->GetProperty()->SetPointSize(static_cast<float>(options.point_size_px));
    actor->GetProperty()->LightingOff();
    renderer->AddActor(actor);
  }
  const VtkErrorCapture window_errors(window);
  window->Render();
  vtkNew<vtkWindowToImageFilter> grab;
  const VtkErrorCapture grab_errors(grab);
  grab->SetInput(window);
  grab->SetInputBufferTypeToRGB();
  grab->ReadFrontBufferOff();
  grab->ShouldRerenderOff();
  grab->Update();
  const std::string error =
      !window_errors.error().empty() ? window_errors.error() : grab_errors.error();
  Check(error.empty(), "3D views: VTK: ", error);
  vtkImageData* pixels = grab->GetOutput();
  int dims[3] = {0, 0, 0};
  pixels->GetDimensions(dims);
  auto* data = vtkUnsignedCharArray::SafeDownCast(pixels->GetPointData()->GetScalars());
  Check(data != nullptr && dims[0] == width && dims[1] == view_height &&
            data->GetNumberOfComponents() == 3,
        "3D views: VTK returned an image of ", dims[0], "x", dims[1], " instead of ", width, "x",
        view_height);
  RgbImage image(width, view_height, 3, 0);
  const uint8_t* in = data->GetPointer(0);
  for (int y = 0; y < view_height; ++y) {  // VTK's rows start at the bottom
    std::copy(in + static_cast<size_t>(3) * width * (view_height - 1 - y),
              in + static_cast<size_t>(3) * width * (view_height - y),
              image.data.begin() + static_cast<std::ptrdiff_t>(3) * width * y);
  }
  return image;
}

namespace {

// Returns the median z of a cloud (0 when empty).
double MedianDepth(const PointCloud& cloud) {
  if (cloud.size() == 0) return 0;
  std::vector<float> z;
  z.reserve(cloud.size());
  for (const auto& p : cloud.points_in_cam_m) z.push_back(p[2]);
  std::nth_element(z.begin(), z.begin() + static_cast<std::ptrdiff_t>(z.size() / 2), z.end());
  return z[z.size() / 2];
}

}  // namespace

ExampleViews3d WriteExampleViews3d(const Split& split, const std::vector<std::string>& frame_ids,
                                   const std::vector<FigureMethod>& methods,
                                   const PointCloudViewOptions& options, const fs::path& out_dir) {
  options.Check();
  ExampleViews3d result;
  if (frame_ids.empty()) return result;
  const RenderDisplay display(options.display);
  std::unique_ptr<PointCloudPairRenderer> renderer;
  if (display.ok()) {
    renderer = std::make_unique<PointCloudPairRenderer>(display, options);
    result.display = display.description();
  } else {
    result.note = "3D views not rendered: " + display.why_not() +
                  "; the .vtp point clouds are written";
  }
  const std::vector<std::string> names = SafeFileNames(frame_ids);
  CreateDirectories(out_dir / "examples");
  for (size_t r = 0; r < frame_ids.size(); ++r) {
    const int64_t index = split.FindFrame(frame_ids[r]);
    if (index < 0) continue;
    const FrameRecord& frame = split.frames[static_cast<size_t>(index)];
    if (frame.gt.empty()) continue;
    const FrameFigures figures = LoadFrameFigures(split, frame, methods);
    const int stride =
        PointStrideForBudget(figures.gt.width, figures.gt.height, options.max_points);
    const PointCloud gt = BackProjectDepth(figures.gt, figures.rgb, frame.camera, stride);
    FrameViews3d& views = result.frames[frame.id];
    const std::string stem = "examples/" + names[r];
    WritePointCloudVtp(gt, out_dir / (stem + "_gt.vtp"));
    views.clouds.push_back(stem + "_gt.vtp");
    const double target_m = MedianDepth(gt);
    const Camera camera = frame.camera.width == figures.gt.width
                              ? frame.camera
                              : frame.camera.Rescaled(figures.gt.width, figures.gt.height);
    for (size_t m = 0; m < methods.size(); ++m) {
      if (figures.predictions[m].empty()) continue;
      const PointCloud pred =
          BackProjectDepth(figures.predictions[m], figures.rgb, frame.camera, stride);
      const std::string cloud_path = stem + "_m" + std::to_string(m) + ".vtp";
      WritePointCloudVtp(pred, out_dir / cloud_path);
      views.clouds.push_back(cloud_path);
      if (renderer == nullptr) continue;
      RgbImage image;
      try {
        image = renderer->Render(pred, gt, camera, target_m);
      } catch (const Error& error) {
        result.note = std::string("3D views not rendered: ") + error.what() +
                      "; the .vtp point clouds are written";
        renderer.reset();
        continue;
      }
      const std::string png = stem + "_m" + std::to_string(m) + "_3d.png";
      WriteRgb(out_dir / png, image);
      views.images.emplace_back(png, methods[m].result->method +
                                         " (left) and ground truth (right) in 3D, from above "
                                         "and behind the camera");
    }
  }
  return result;
}

}  // namespace dnd
