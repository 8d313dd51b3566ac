// axisctl's subcommands over an open bus. Each returns the exit code, or throws Failure / UsageError.
#pragma once

#include "cli.hpp"
#include "client.hpp"

namespace axisctl {

int run_command(const Invocation& inv, Client& client);

}  // namespace axisctl
