#include "firmware/node/handoff.hpp"

namespace firmware::handoff {

namespace {
// Set only by tests (single-threaded there); production images never call set_preemption_hook.
PreemptionHook g_hook = nullptr;
void* g_context = nullptr;
}  // namespace

void set_preemption_hook(PreemptionHook hook, void* context) noexcept {
  g_hook = hook;
  g_context = context;
}

void preemption_point(Point p) noexcept {
  if (g_hook != nullptr) g_hook(p, g_context);
}

}  // namespace firmware::handoff
