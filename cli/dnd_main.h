// What the `dnd` binary does with its arguments, callable from a test: dispatch through the
// command table, and print every failure as one line "error: <message>" with exit code 1.
#pragma once

#include <string>
#include <vector>

namespace dnd {

// Runs `dnd ARGS...` (without the program name) and returns the exit code; prints the help for
// no command, and the built names of a group ("dnd ingest") that lacks its second word.
int RunDnd(std::vector<std::string> args);

}  // namespace dnd
