// axisctl track: two axes follow a streamed path over CAN (docs/tracking.md "Over CAN").
#pragma once

#include "cli.hpp"
#include "client.hpp"

namespace axisctl {

int track(const Invocation& inv, Client& client);

}  // namespace axisctl
