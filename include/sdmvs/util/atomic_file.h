// Atomic file writes: content goes to "<path>.tmp.<host>.<pid>" and is renamed over `path` only
// after it was written and flushed completely, so a final name never shows a partial file.
#pragma once
#include <functional>
#include <ostream>
#include <string>

namespace sdmvs {

// Calls write(stream) on a temporary file, then renames it to `path`. Throws Error naming
// `path` if the folder is not writable, the disk is full or write() throws; the temporary
// file is removed in every failure case.
void WriteFileAtomically(const std::string& path, const std::function<void(std::ostream&)>& write);

// Creates `folder` (and its parents) and writes and removes a small file in it, so that a
// read-only or missing output location is reported before hours of work, not after. The probe
// is named "<folder>/.sdmvs-probe.tmp.<pid>" (a temporary name). Throws Error naming `folder`.
void CheckFolderWritable(const std::string& folder);

}  // namespace sdmvs
