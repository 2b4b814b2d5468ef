// texsal: saliency on textured meshes. Errors are caught here and printed as one line.
#include <algorithm>
#include <cstdio>
#include <exception>
#include <new>

#include "cli/commands.h"
#include "texsal/mesh/error.h"

namespace texsal::cli {
std::vector<CommandEntry>& command_registry() {
  static std::vector<CommandEntry> registry;
  return registry;
}
}  // namespace texsal::cli

int main(int argc, char** argv) {
  CLI::App app{"texsal: visual saliency on textured 3D meshes"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "texsal 0.1.0");
  auto& commands = texsal::cli::command_registry();
  std::stable_sort(commands.begin(), commands.end(),
                   [](const auto& a, const auto& b) { return a.order < b.order; });
  for (const auto& c : commands) c.factory(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const texsal::Error& e) {
    std::fprintf(stderr, "texsal: error: %s\n", e.what());
    return 1;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "texsal: error: out of memory\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "texsal: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
