// The splash command: one executable, one subcommand per capability (tools/cli.h).
// Exit codes: 0 ok, 1 runtime failure, 2 usage or configuration error.
#include <cstdio>
#include <new>

#include "tools/cli.h"

int main(int argc, char** argv) {
  try {
    splash::tools::CliCall call;
    for (int i = 0; i < argc; ++i) call.args.emplace_back(argv[i]);
    return splash::tools::RunCli(std::move(call));
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr,
                 "splash: out of memory: the request needs more memory than this machine has "
                 "(make the run smaller: fewer grains, frames or a shorter box)\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "splash: unexpected error: %s\n", e.what());
    return 1;
  }
}
