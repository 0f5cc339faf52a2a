// cli/main.cpp — the phongrt executable: subcommand dispatch and the one place errors are caught and
// printed as "phongrt: error: <file>: <what>".
#include "commands.h"

#include "phongrt/error.h"
#include "phongrt/isa.h"
#include "phongrt/version.h"

#include <fmt/core.h>

#include <cstdio>
#include <exception>

int main(int argc, char** argv) {
  using namespace phongrt;
  CLI::App app{"phongrt — a Phong / Blinn-Phong ray tracer on Embree", "phongrt"};
  app.set_version_flag("--version", std::string("phongrt ") + std::string(version()) + " (kernels: " +
                                        isa_name(best_isa()) + ")");
  app.require_subcommand(1);
  cli::Runner run;
  cli::add_render_command(app, run);
  cli::add_compare_command(app, run);
  cli::add_info_command(app, run);
  cli::add_study_command(app, run);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    fmt::print(stderr, "phongrt: error: {} (see phongrt --help)\n", e.what());
    return 2;
  }

  try {
    return run ? run() : 2;
  } catch (const Error& e) {
    fmt::print(stderr, "phongrt: error: {}\n", e.what());
    return e.kind() == ErrorKind::output ? 1 : 2;
  } catch (const std::bad_alloc&) {
    fmt::print(stderr, "phongrt: error: out of memory\n");
    return 1;
  } catch (const std::exception& e) {
    fmt::print(stderr, "phongrt: error: {}\n", e.what());
    return 1;
  }
}
