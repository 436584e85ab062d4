// An X display for VTK's offscreen rendering (Debian's VTK 9.1 renders through GLX only: no
// OSMesa, no EGL). The display in $DISPLAY when one answers with GLX; otherwise a private
// `Xvfb` (scripts/install-deps.sh installs it) started for this object's lifetime. VTK aborts
// the process when it opens no display itself, so it is always handed this one. A non-empty
// DND_NO_GL_RENDER other than "0" turns rendering off (why_not() says so): the sanitizer CI
// build sets it, because Mesa's GL driver leaks a few bytes from a module it unloads, which
// LeakSanitizer can neither name nor suppress.
#pragma once

#include <string>
#include <sys/types.h>

namespace dnd {

// Options of RenderDisplay.
struct RenderDisplayOptions {
  // Start a private Xvfb when $DISPLAY gives no usable display.
  bool start_xvfb = true;
  // How long to wait for Xvfb to announce its display, seconds.
  double xvfb_timeout_s = 10;
};

// Opens (or starts) an X display with GLX; ok() says whether one could be had, why_not() why
// not (one line).
class RenderDisplay {
 public:
  explicit RenderDisplay(const RenderDisplayOptions& options = {});
  ~RenderDisplay();
  RenderDisplay(const RenderDisplay&) = delete;
  RenderDisplay& operator=(const RenderDisplay&) = delete;

  // Returns true when rendering can use x_display().
  bool ok() const { return display_ != nullptr; }
  // Returns why there is no display (empty when ok()).
  const std::string& why_not() const { return why_not_; }
  // Returns the X Display* (for vtkRenderWindow::SetDisplayId), null when !ok().
  void* x_display() const { return display_; }
  // Returns which display is used, e.g. "DISPLAY :0" or "Xvfb :3 (started by dnd)".
  const std::string& description() const { return description_; }

 private:
  // Opens `name` (null: $DISPLAY) and checks GLX; sets why_not_ on failure.
  bool Open(const char* name);
  // Starts Xvfb and opens its display; sets why_not_ on failure.
  bool StartXvfb(double timeout_s);
  void StopXvfb();

  void* display_ = nullptr;
  pid_t xvfb_pid_ = -1;
  std::string why_not_;
  std::string description_;
};

}  // namespace dnd
