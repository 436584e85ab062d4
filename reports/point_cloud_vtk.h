// Internal to reports/: a PointCloud as VTK PolyData (for the .vtp writer and the renderer).
#pragma once

#include <string>

#include <vtkObject.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>

#include "reports/point_cloud.h"

namespace dnd {

// Returns `cloud` as PolyData: its points, one vertex cell per point, and the point scalars
// "rgb" (unsigned char, 3 components).
vtkSmartPointer<vtkPolyData> PointCloudToPolyData(const PointCloud& cloud);

// Catches the ErrorEvents of a VTK object while alive (VTK would print them and go on) and
// keeps the first message.
class VtkErrorCapture {
 public:
  explicit VtkErrorCapture(vtkObject* object);
  ~VtkErrorCapture();
  VtkErrorCapture(const VtkErrorCapture&) = delete;
  VtkErrorCapture& operator=(const VtkErrorCapture&) = delete;

  // Returns the first error message on one line (empty when none).
  const std::string& error() const { return error_; }

 private:
  vtkObject* object_;
  unsigned long tag_ = 0;
  std::string error_;
};

}  // namespace dnd
