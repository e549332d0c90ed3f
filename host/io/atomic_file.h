// Files that other programs read are replaced whole or not at all: the contents go to a
// temporary file in the same directory, are fsync'd, then renamed over the target.
#pragma once

#include <filesystem>
#include <string_view>

namespace goniocal::io {

// Writes `contents` to `path` atomically. Throws Error(io) naming the path on any failure;
// on failure the previous file (if any) is untouched and no temporary is left behind.
void write_file_atomically(const std::filesystem::path& path, std::string_view contents);

// fsyncs the directory that holds `path`, so a rename or a new file survives a power cut.
void sync_parent_directory(const std::filesystem::path& path);

// Creates `dir` and any missing parents (as std::filesystem::create_directories) so that they
// survive a power cut: each directory made is fsync'd into its parent (a new directory's entry
// is only durable once its parent is synced). Throws Error(io) naming the directory.
void create_directories_durably(const std::filesystem::path& dir);

// Removes from `dir` (not below it) the temporaries write_file_atomically leaves when the
// process dies between creating one and renaming it (".NAME.tmpXXXXXX"); nothing else. Call it
// only while no other process writes into `dir`. Returns how many were removed; a missing `dir`
// is none. Throws Error(io) naming a file that cannot be removed.
size_t remove_abandoned_temporaries(const std::filesystem::path& dir);

}  // namespace goniocal::io
