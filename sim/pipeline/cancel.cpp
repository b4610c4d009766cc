#include "sim/pipeline/cancel.h"

#include <atomic>

namespace quadsun {
namespace {
std::atomic<bool> g_cancel{false};
}

void RequestCancel() { g_cancel.store(true, std::memory_order_relaxed); }
void ClearCancel() { g_cancel.store(false, std::memory_order_relaxed); }
bool CancelRequested() { return g_cancel.load(std::memory_order_relaxed); }
void ThrowIfCancelled() {
  if (CancelRequested()) throw Cancelled();
}

}  // namespace quadsun
