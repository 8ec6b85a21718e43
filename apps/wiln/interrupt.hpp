#pragma once
// Ctrl-C (SIGINT) and SIGTERM during a long run (a teach, a repeat, a replay): the first one asks the run to stop
// at its next progress report, by throwing wiln::Error from there, so that every destructor runs — a teach
// keeps every cell and the path committed so far and marks its map incomplete (teach_session.cpp), run folders
// are not left half-written. A second signal ends the process at once (the default action).
#include <string>

namespace wiln::cli {

// Installs the handlers (idempotent).
void install_interrupt_handler();
// Whether a signal arrived since install_interrupt_handler().
bool interrupted();
// Throws wiln::Error("<what> interrupted by SIGINT/SIGTERM …") when a signal arrived.
void throw_if_interrupted(const std::string& what);

}  // namespace wiln::cli
