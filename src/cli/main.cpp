// texsal: saliency on textured meshes. Errors are caught here and printed as one line.
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <new>
#include <string>

#include "cli/commands.h"
#include "texsal/mesh/error.h"

#ifndef TEXSAL_VERSION
#error "TEXSAL_VERSION must be defined by the build (src/cli/CMakeLists.txt)"
#endif

namespace texsal::cli {
std::vector<CommandEntry>& command_registry() {
  static std::vector<CommandEntry> registry;
  return registry;
}

namespace {
char** g_argv = nullptr;
}

void run_network_binary(const char* command) {
#ifdef TEXSAL_NN_EXECUTABLE
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  const std::string nn = (self.parent_path() / TEXSAL_NN_EXECUTABLE).string();
  if (!ec && g_argv && ::access(nn.c_str(), X_OK) == 0) {
    std::fflush(nullptr);
    ::execv(nn.c_str(), g_argv);
  }
  throw Error(std::string(command) + ": cannot start " + nn + " (" +
              (ec ? ec.message() : std::strerror(errno)) +
              "), which runs the network commands; rebuild with scripts/setup");
#else
  throw Error(std::string(command) +
              ": this texsal was built without LibTorch (-DTEXSAL_WITH_TORCH=OFF)");
#endif
}
}  // namespace texsal::cli

int main(int argc, char** argv) {
  texsal::cli::g_argv = argv;
  CLI::App app{"texsal: visual saliency on textured 3D meshes"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("texsal ") + TEXSAL_VERSION);
  auto& commands = texsal::cli::command_registry();
  std::stable_sort(commands.begin(), commands.end(),
                   [](const auto& a, const auto& b) { return a.order < b.order; });
  for (const auto& c : commands) c.factory(app);
  try {
#ifdef TEXSAL_NN_EXECUTABLE
    // train is all network: hand it over before parsing, so that its --help is the real one.
    if (argc > 1 && std::strcmp(argv[1], "train") == 0) texsal::cli::run_network_binary("train");
#endif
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
