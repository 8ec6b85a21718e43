// wiln: lidar teach and repeat. Subcommands are registered by the cmd_*.cpp files (see commands.hpp).
#include <algorithm>
#include <exception>
#include <iostream>

#include "commands.hpp"
#include "wiln/core/error.hpp"

namespace wiln::cli {
std::vector<Command>& registry() {
  static std::vector<Command> r;
  return r;
}
}  // namespace wiln::cli

int main(int argc, char** argv) {
  CLI::App app{"wiln: Weather-Invariant Lidar-based Navigation (teach and repeat)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "wiln 0.1.0");
  int exit_code = 0;
  auto& cmds = wiln::cli::registry();
  std::sort(cmds.begin(), cmds.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
  for (auto& c : cmds) c.setup(app, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const wiln::Error& e) {
    std::cerr << "wiln: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "wiln: internal error: " << e.what() << "\n";
    return 3;
  }
  return exit_code;
}
