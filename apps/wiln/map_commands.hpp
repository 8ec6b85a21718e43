#pragma once
// Subcommands of `wiln map` (map database, docs/store.md). Like the top-level commands (commands.hpp), each
// registers itself at static-initialisation time from its own source file, so a new one (e.g. `wiln map
// build`) is one new cmd_map_<name>.cpp:
//
//   const wiln::cli::MapRegistrar reg{{"build", [](CLI::App& map, int& exit_code) {
//     CLI::App* sub = map.add_subcommand("build", "...");
//     ...
//     sub->callback([&exit_code] { exit_code = ...; });
//   }}};
//
// `map` is the `wiln map` subcommand; callbacks set the exit code through `exit_code`. Throwing wiln::Error
// prints "wiln: error: ..." and exits with 2.
#include "commands.hpp"

namespace wiln::cli {

std::vector<Command>& map_registry();

struct MapRegistrar {
  explicit MapRegistrar(Command c) { map_registry().push_back(std::move(c)); }
};

}  // namespace wiln::cli
