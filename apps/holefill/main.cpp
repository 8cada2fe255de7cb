// holefill: range scans to clean, watertight meshes. See README.md.
#include <csignal>
#include <cstdio>
#include <exception>
#include <map>
#include <string>

#include "cli.h"
#include "version.h"

namespace {

// An interrupt removes the temporary files of outputs being written, then
// ends the process as the signal would have (status 128 + signal).
extern "C" void remove_temporaries_and_die(int signal_number) {
  holefill::remove_temporary_files();
  std::signal(signal_number, SIG_DFL);
  std::raise(signal_number);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace holefill;
  for (int signal_number : {SIGINT, SIGTERM, SIGHUP}) std::signal(signal_number, remove_temporaries_and_die);
  cli::set_command_line(argc, argv);
  CLI::App app{"holefill: turn laser range scans into clean, watertight meshes"};
  app.set_version_flag("--version", std::string(cli::version_text()),
                       "print the version (and the git commit) and exit");
  app.require_subcommand(1);
  bool quiet = false;
  app.add_flag("-q,--quiet", quiet, "no progress on stderr (before or after the command's name)");
  app.fallthrough();  // so that `holefill reconstruct ... --quiet` works too
  std::map<CLI::App*, cli::RunFn> runs;
  for (const cli::Command& command : cli::commands()) {
    CLI::App* sub = app.add_subcommand(command.name, command.description);
    runs[sub] = command.setup(*sub);
  }
  // After the subcommands, which would take it for their help too.
  app.footer(cli::features_text());
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 1;
  }
  cli::set_quiet(quiet);
  try {
    for (auto& [sub, run] : runs)
      if (sub->parsed()) return run();
    return 1;
  } catch (const cli::UsageError& e) {
    std::fprintf(stderr, "holefill: %s\n", e.what());
    return 1;
  } catch (const InputError& e) {
    std::fprintf(stderr, "holefill: %s\n", cli::with_flag_names(e.what()).c_str());
    return 2;
  } catch (const IoError& e) {  // names paths and the system's words, never option fields
    std::fprintf(stderr, "holefill: %s\n", e.what());
    return 3;
  } catch (const ResourceError& e) {
    std::fprintf(stderr, "holefill: %s\n", cli::with_flag_names(e.what()).c_str());
    return 6;
  } catch (const NumericError& e) {
    std::fprintf(stderr, "holefill: %s\n", cli::with_flag_names(e.what()).c_str());
    return 4;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "holefill: internal error: %s\n", e.what());
    return 5;
  }
}
