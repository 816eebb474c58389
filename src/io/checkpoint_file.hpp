#pragma once
// checkpoint.h5: a StateArchive (core/state_archive.hpp) as one HDF5 dataset per entry under
// /state (names with '/' become groups; text entries are uint8 datasets with the attribute
// text = 1). Written as NAME.partial, flushed to disk and renamed: a kill at any moment leaves
// either the previous checkpoint or the new one, never a truncated file under the final name.
#include <filesystem>

#include "core/state_archive.hpp"

namespace ringflow {

void write_checkpoint(const std::filesystem::path& path, const StateArchive& archive);
// Throws CheckpointError naming the file when it is missing, unreadable or not a checkpoint.
StateArchive read_checkpoint(const std::filesystem::path& path);

}  // namespace ringflow
