// The setpoint stream at the depth the axis images use, compiled into the firmware library so that every build
// (Cortex-M4F float and fixed, the fuzz build) compiles it and the nm check sees what it links.
#include "firmware/axis/setpoint_stream.hpp"

namespace firmware::axis {

template class SetpointStream<32>;
template class SetpointStream<64>;

}  // namespace firmware::axis
