#pragma once
// Cooperative cancellation of long library calls: the Python module's Ctrl-C. A caller (the
// module's watcher of SIGINT) requests it; the long loops poll it at their checkpoints — every
// 256-point chunk of a sweep or an error map, every stage of a diagnosis — and a requested cancel
// ends the call with Cancelled (not an InputError: nothing was wrong with the input). The request
// is process-wide (a Ctrl-C stops whatever the process is computing) and stays until cleared.
// The command-line tool never requests it: SIGINT ends the process as before.
#include <stdexcept>

namespace quadsun {

struct Cancelled : std::runtime_error {
  Cancelled() : std::runtime_error("cancelled") {}
};

void RequestCancel();
void ClearCancel();
bool CancelRequested();  // a relaxed atomic load: cheap enough for every chunk
// Throws Cancelled when a cancel was requested.
void ThrowIfCancelled();

}  // namespace quadsun
