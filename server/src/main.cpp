// pss: the predictive simulation scheme for watching a remote robot over a bad network.
#include <cstring>
#include <exception>
#include <iostream>

#include "cli/args.hpp"
#include "cli/commands.hpp"
#include "pss/predictor/types.hpp"

namespace {

void print_help() {
  std::cout
      << "usage: pss <command> [options]   (pss <command> --help for its options)\n\n"
         "PSS predicts where a remote robot is now from sparse sync messages, by simulating its\n"
         "planner, collision avoidance and sensors, and renders it in the shared 3D model.\n\n"
         "pss --version prints the version.\n\n"
         "commands:\n";
  for (const auto& c : pss::cli::kCommands) {
    std::string name = c.name;
    name.resize(12, ' ');
    std::cout << name << c.summary << "\n";
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 2 && std::strcmp(argv[1], "--version") == 0) {
    std::cout << "pss " PSS_VERSION "\n";
    return 0;
  }
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0 ||
      std::strcmp(argv[1], "help") == 0) {
    print_help();
    return argc < 2 ? 2 : 0;
  }
  for (const auto& c : pss::cli::kCommands) {
    if (std::strcmp(argv[1], c.name) != 0) continue;
    try {
      return c.run(argc - 2, argv + 2);
    } catch (const pss::cli::UsageError& e) {
      std::cerr << "pss " << c.name << ": " << e.what() << "\n";
      return 2;
    } catch (const pss::Error& e) {
      std::cerr << "pss " << c.name << ": " << e.what() << "\n";
      return 1;
    } catch (const std::exception& e) {
      std::cerr << "pss " << c.name << ": internal error: " << e.what() << "\n";
      return 3;
    }
  }
  std::cerr << "pss: unknown command '" << argv[1] << "' (see pss --help)\n";
  return 2;
}
