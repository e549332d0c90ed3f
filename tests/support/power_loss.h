// Power loss, replayed: from the record of a real program's file operations (made by the
// LD_PRELOAD shim power_loss_trace.c), the directory a power cut at any moment would leave.
//
// The model (Linux, ext4 in its default data=ordered mode, taken at its weakest where POSIX
// allows it; docs/RELIABILITY.md "Power loss"):
// - A file's data written since its last fsync/fdatasync is not durable. At the cut, of the
//   writes (and truncations) made since, a prefix in program order reached the disk, the first
//   write after that prefix is torn at a random byte (ext4 commits data in blocks, so a longer
//   write keeps a prefix), and the rest are lost. In one variant the torn write's kept part is
//   zeros (the size reached the disk, the data did not: data=writeback, or an unwritten extent).
//   fsync/fdatasync of the file makes all of its data so far durable (fdatasync includes the
//   size: it is needed to read the data back).
// - A directory entry made, replaced or removed (open with O_CREAT, mkdir, rename, unlink,
//   rmdir) is durable only once that directory itself is fsync'd. Until then, at the cut, a
//   prefix (in program order) of that directory's pending entry changes took effect. Syncing a
//   file does not make its name durable. (ext4 is kinder: a journal commit for any fsync carries
//   every earlier metadata change; a program that is right here is right there, not conversely.)
// - sync/syncfs makes everything durable. close makes nothing durable.
// The root directory (where tracing began) and what it held then are durable.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

namespace goniocal::testing::power_loss {

struct Op {
  enum Kind { root, base_file, base_dir, open, write, trunc, fsync, fdatasync, sync, rename, unlink, rmdir, mkdir, close };
  Kind kind = root;
  uint64_t ino = 0;
  std::string flags;        // open: c created, t truncated, d directory
  std::string path, path2;  // relative to the root
  uint64_t offset = 0, length = 0;
  std::string data;  // write, base_file
};

// Reads a trace; throws std::runtime_error naming the file and record on anything malformed or
// on an operation the shim reported it could not trace (writes through stdio, ...).
std::vector<Op> read_trace(const std::filesystem::path& path);

enum class Cut {
  worst,   // nothing unsynced survives: every pending write and entry change lost
  random,  // a random prefix of each file's and directory's pending changes, the next write torn
};

// What one built state holds beyond the files.
struct StateInfo {
  size_t writes_torn = 0, writes_zeroed = 0, writes_lost = 0, entry_changes_lost = 0;
};

class Replay {
 public:
  explicit Replay(std::vector<Op> ops);

  size_t size() const { return ops_.size(); }
  const Op& op(size_t i) const { return ops_[i]; }
  size_t applied() const { return applied_; }
  // Applies operations up to (excluding) `end`; replays only go forward.
  void advance_to(size_t end);

  // Writes into `out` (which must not exist) the directory a cut right now would leave.
  StateInfo build(const std::filesystem::path& out, Cut cut, std::mt19937& rng) const;

  // The durable data of the file now at `path` (its name durable or not): what a sync made
  // safe. false when no file is there.
  bool durable_data(const std::string& path, std::string& data) const;
  // Whether `path`'s entry and every directory above it are durable now, and the durable
  // content of the file that entry names.
  bool durably_named(const std::string& path, std::string& data) const;
  // The current (volatile) contents of `path`, as the program sees it.
  bool current_data(const std::string& path, std::string& data) const;
  // Every complete version renamed onto `path` so far (atomic replacements), and the file each
  // first rename replaced.
  const std::map<std::string, std::set<std::string>>& renamed_versions() const { return versions_; }

 private:
  struct Pending {
    bool truncate = false;
    uint64_t offset = 0;
    std::string data;  // write
    uint64_t length = 0;  // truncate
  };
  struct DirChange {
    enum Kind { link, unlink, rename } kind = link;
    std::string name, name2;
    int node = -1;
  };
  struct Node {
    bool dir = false;
    std::string durable, current;
    std::vector<Pending> pending;
    std::map<std::string, int> durable_entries, entries;
    std::vector<DirChange> pending_changes;
  };

  int new_node(bool dir);
  int lookup(const std::string& path) const;  // current namespace; -1 when absent
  int parent_of(const std::string& path, std::string& leaf) const;
  int node_of_ino(uint64_t ino, size_t index) const;
  void apply(const Op& op, size_t index);
  void sync_node(Node& n);
  void write_tree(const std::filesystem::path& out, int dir, const std::vector<std::map<std::string, int>>& entries,
                  const std::vector<std::string>& contents, std::set<int>& seen) const;

  std::vector<Op> ops_;
  size_t applied_ = 0;
  std::vector<Node> nodes_;
  std::map<uint64_t, int> by_ino_;
  int root_ = -1;
  std::map<std::string, std::set<std::string>> versions_;
};

// While alive, child processes started from this one run under the trace shim: `shim` preloaded,
// recording what happens under `root` into `log` (ASan's link-order check off: the shim is not
// instrumented). The environment is restored on destruction.
class TracedChildren {
 public:
  TracedChildren(const std::filesystem::path& shim, const std::filesystem::path& root, const std::filesystem::path& log);
  ~TracedChildren();
  TracedChildren(const TracedChildren&) = delete;
  TracedChildren& operator=(const TracedChildren&) = delete;

 private:
  std::map<std::string, std::pair<bool, std::string>> saved_;  // name -> (was set, value)
};

// The operation indices right after every fsync/fdatasync/sync: the moments a program has just
// been told its data is safe.
std::vector<size_t> sync_points(const std::vector<Op>& ops);

}  // namespace goniocal::testing::power_loss
