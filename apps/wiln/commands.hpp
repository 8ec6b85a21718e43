#pragma once
// Each subcommand lives in its own cmd_<name>.cpp and registers itself here at static-initialisation time,
// so adding a command touches no shared file.
#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

namespace wiln::cli {

// setup(app) adds the subcommand to `app` and sets its callback. The callback returns the exit code
// through `exit_code`.
struct Command {
  std::string name;
  std::function<void(CLI::App& app, int& exit_code)> setup;
};

std::vector<Command>& registry();

struct Registrar {
  explicit Registrar(Command c) { registry().push_back(std::move(c)); }
};

}  // namespace wiln::cli
