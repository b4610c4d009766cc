#pragma once
// The merge of shards: `quadsun merge` of simulate, errormap and trade runs (docs/output.md).
#include <H5Cpp.h>

#include <functional>
#include <string>
#include <vector>

#include "sim/io/hdf5_stream.h"
#include "sim/pipeline/scenario.h"

namespace quadsun {

// Merges the shard files of one `quadsun simulate --shard` or `quadsun errormap --shard` run
// into `out`: every per-point dataset concatenated in shard order (their values equal an
// unsharded run's; re-chunked and compressed with `c`), the other datasets, groups and root
// attributes copied from shard 0 except the datasets named in `replaced`, which `finish` writes
// (the error map's statistics, errormap_stream.h). InputError names the file that is missing,
// repeated, incomplete or of another run. Returns the merged point count.
using MergeFinish = std::function<void(H5::H5File&, H5::Group& root, const Scenario& sc)>;
size_t MergeSweepShards(const std::vector<std::string>& inputs, const std::string& out, int threads,
                        const Compression& c, const std::vector<std::string>& replaced = {},
                        const MergeFinish& finish = {});

// "simulate", "errormap" or "trade": what wrote the HDF5 file (InputError when none of them).
std::string QuadsunFileKind(const std::string& path);

}  // namespace quadsun
