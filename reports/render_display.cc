#include "reports/render_display.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <X11/Xlib.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <vector>

extern char** environ;

namespace dnd {

RenderDisplay::RenderDisplay(const RenderDisplayOptions& options) {
  const char* off = std::getenv("DND_NO_GL_RENDER");
  if (off != nullptr && off[0] != '\0' && std::string(off) != "0") {
    why_not_ = "rendering turned off by DND_NO_GL_RENDER";
    return;
  }
  const char* env = std::getenv("DISPLAY");
  if (env != nullptr && env[0] != '\0') {
    if (Open(nullptr)) {
      description_ = std::string("DISPLAY ") + env;
      return;
    }
  } else {
    why_not_ = "no X display (DISPLAY is unset)";
  }
  if (!options.start_xvfb) return;
  const std::string before = why_not_;
  if (!StartXvfb(options.xvfb_timeout_s)) why_not_ = before + "; " + why_not_;
}

RenderDisplay::~RenderDisplay() {
  if (display_ != nullptr) XCloseDisplay(static_cast<Display*>(display_));
  StopXvfb();
}

bool RenderDisplay::Open(const char* name) {
  Display* display = XOpenDisplay(name);
  if (display == nullptr) {
    why_not_ = std::string("cannot open X display ") +
               (name != nullptr ? name : std::getenv("DISPLAY"));
    return false;
  }
  int opcode = 0, event = 0, error = 0;
  if (!XQueryExtension(display, "GLX", &opcode, &event, &error)) {
    why_not_ = std::string("X display ") + DisplayString(display) + " has no GLX";
    XCloseDisplay(display);
    return false;
  }
  display_ = display;
  why_not_.clear();
  return true;
}

bool RenderDisplay::StartXvfb(double timeout_s) {
  int fds[2];
  if (pipe(fds) != 0) {
    why_not_ = "Xvfb: pipe failed";
    return false;
  }
  const std::string fd = std::to_string(fds[1]);
  std::vector<std::string> args = {"Xvfb",   "-displayfd", fd,         "-screen", "0",
                                   "1280x1024x24", "-nolisten", "tcp", "-noreset"};
  std::vector<char*> argv;
  for (std::string& arg : args) argv.push_back(arg.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addclose(&actions, fds[0]);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = -1;
  const int spawned = posix_spawnp(&pid, "Xvfb", &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(fds[1]);
  if (spawned != 0) {
    close(fds[0]);
    why_not_ = std::string("cannot start Xvfb (") + std::strerror(spawned) +
               "; scripts/install-deps.sh installs it)";
    return false;
  }
  xvfb_pid_ = pid;
  // Xvfb writes its display number and a newline to the pipe once it accepts clients.
  std::string number;
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::milliseconds(static_cast<int>(1000 * timeout_s));
  while (number.empty() || number.back() != '\n') {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                          deadline - std::chrono::steady_clock::now())
                          .count();
    pollfd poll_fd{fds[0], POLLIN, 0};
    if (left <= 0 || poll(&poll_fd, 1, static_cast<int>(left)) <= 0) break;
    char buffer[32];
    const ssize_t n = read(fds[0], buffer, sizeof(buffer));
    if (n <= 0) break;
    number.append(buffer, static_cast<size_t>(n));
  }
  close(fds[0]);
  if (number.empty() || number.back() != '\n') {
    StopXvfb();
    why_not_ = "Xvfb announced no display within " + std::to_string(static_cast<int>(timeout_s)) +
               " s";
    return false;
  }
  number.pop_back();
  const std::string name = ":" + number;
  if (!Open(name.c_str())) {
    StopXvfb();
    return false;
  }
  description_ = "Xvfb " + name + " (started by dnd)";
  return true;
}

void RenderDisplay::StopXvfb() {
  if (xvfb_pid_ <= 0) return;
  kill(xvfb_pid_, SIGTERM);
  int status = 0;
  waitpid(xvfb_pid_, &status, 0);
  xvfb_pid_ = -1;
}

}  // namespace dnd
