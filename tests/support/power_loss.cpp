#include "power_loss.h"

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace goniocal::testing::power_loss {
namespace {

std::string decode(const std::string& s) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size()) {
      out.push_back(static_cast<char>(std::stoi(s.substr(i + 1, 2), nullptr, 16)));
      i += 2;
    } else {
      out.push_back(s[i]);
    }
  }
  return out == "." ? "" : out;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> words;
  std::istringstream in(line);
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

void apply_pending(std::string& content, const std::string& data, uint64_t offset) {
  if (content.size() < offset + data.size()) content.resize(offset + data.size(), '\0');
  content.replace(offset, data.size(), data);
}

}  // namespace

std::vector<Op> read_trace(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("power-loss trace '" + path.string() + "' cannot be read");
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();
  std::vector<Op> ops;
  size_t pos = 0;
  for (int number = 1; pos < text.size(); ++number) {
    const size_t newline = text.find('\n', pos);
    auto bad = [&](const std::string& why) {
      return std::runtime_error("power-loss trace '" + path.string() + "' record " + std::to_string(number) + ": " + why);
    };
    if (newline == std::string::npos) throw bad("no newline");
    const std::string line = text.substr(pos, newline - pos);
    pos = newline + 1;
    const std::vector<std::string> w = split(line);
    if (w.empty()) throw bad("empty record");
    auto need = [&](size_t n) {
      if (w.size() != n) throw bad("'" + line + "' has " + std::to_string(w.size()) + " fields, not " + std::to_string(n));
    };
    auto data_of = [&](uint64_t length) {
      if (pos + length + 1 > text.size() || text[pos + length] != '\n') throw bad("data cut short");
      std::string d = text.substr(pos, length);
      pos += length + 1;
      return d;
    };
    Op op;
    const std::string& k = w[0];
    if (k == "unsupported") {
      throw bad("the traced program did something the replay cannot model: " + line);
    } else if (k == "root") {
      need(2);
      op.kind = Op::root;
      op.ino = std::stoull(w[1]);
    } else if (k == "base") {
      need(5);
      op.kind = w[2] == "dir" ? Op::base_dir : Op::base_file;
      op.ino = std::stoull(w[1]);
      op.path = decode(w[3]);
      op.data = data_of(std::stoull(w[4]));
    } else if (k == "open") {
      need(4);
      op.kind = Op::open;
      op.ino = std::stoull(w[1]);
      op.flags = w[2];
      op.path = decode(w[3]);
    } else if (k == "write") {
      need(4);
      op.kind = Op::write;
      op.ino = std::stoull(w[1]);
      op.offset = std::stoull(w[2]);
      op.data = data_of(std::stoull(w[3]));
    } else if (k == "trunc") {
      need(3);
      op.kind = Op::trunc;
      op.ino = std::stoull(w[1]);
      op.length = std::stoull(w[2]);
    } else if (k == "fsync" || k == "fdatasync" || k == "close") {
      need(2);
      op.kind = k == "fsync" ? Op::fsync : k == "fdatasync" ? Op::fdatasync : Op::close;
      op.ino = std::stoull(w[1]);
    } else if (k == "sync") {
      need(1);
      op.kind = Op::sync;
    } else if (k == "rename") {
      need(3);
      op.kind = Op::rename;
      op.path = decode(w[1]);
      op.path2 = decode(w[2]);
    } else if (k == "unlink" || k == "rmdir") {
      need(2);
      op.kind = k == "unlink" ? Op::unlink : Op::rmdir;
      op.path = decode(w[1]);
    } else if (k == "mkdir") {
      need(3);
      op.kind = Op::mkdir;
      op.ino = std::stoull(w[1]);
      op.path = decode(w[2]);
    } else {
      throw bad("unknown record '" + k + "'");
    }
    ops.push_back(std::move(op));
  }
  if (ops.empty() || ops.front().kind != Op::root) {
    throw std::runtime_error("power-loss trace '" + path.string() + "' does not start with its root record");
  }
  return ops;
}

std::vector<size_t> sync_points(const std::vector<Op>& ops) {
  std::vector<size_t> points;
  for (size_t i = 0; i < ops.size(); ++i) {
    if (ops[i].kind == Op::fsync || ops[i].kind == Op::fdatasync || ops[i].kind == Op::sync) points.push_back(i + 1);
  }
  return points;
}

TracedChildren::TracedChildren(const std::filesystem::path& shim, const std::filesystem::path& root,
                               const std::filesystem::path& log) {
  const char* asan = std::getenv("ASAN_OPTIONS");
  const std::map<std::string, std::string> values = {
      {"LD_PRELOAD", shim.string()},
      {"GONIOCAL_POWER_LOSS_DIR", root.string()},
      {"GONIOCAL_POWER_LOSS_LOG", log.string()},
      {"ASAN_OPTIONS", std::string(asan ? asan : "") + (asan && *asan ? ":" : "") + "verify_asan_link_order=0"}};
  for (const auto& [name, value] : values) {
    const char* old = std::getenv(name.c_str());
    saved_[name] = {old != nullptr, old ? old : ""};
    ::setenv(name.c_str(), value.c_str(), 1);
  }
}

TracedChildren::~TracedChildren() {
  for (const auto& [name, old] : saved_) {
    if (old.first) {
      ::setenv(name.c_str(), old.second.c_str(), 1);
    } else {
      ::unsetenv(name.c_str());
    }
  }
}

Replay::Replay(std::vector<Op> ops) : ops_(std::move(ops)) {}

int Replay::new_node(bool dir) {
  nodes_.emplace_back();
  nodes_.back().dir = dir;
  return static_cast<int>(nodes_.size() - 1);
}

int Replay::lookup(const std::string& path) const {
  int at = root_;
  std::istringstream in(path);
  for (std::string part; std::getline(in, part, '/');) {
    if (part.empty()) continue;
    if (at < 0 || !nodes_[static_cast<size_t>(at)].dir) return -1;
    const auto& e = nodes_[static_cast<size_t>(at)].entries;
    auto it = e.find(part);
    if (it == e.end()) return -1;
    at = it->second;
  }
  return at;
}

int Replay::parent_of(const std::string& path, std::string& leaf) const {
  const size_t slash = path.rfind('/');
  leaf = slash == std::string::npos ? path : path.substr(slash + 1);
  const int parent = lookup(slash == std::string::npos ? "" : path.substr(0, slash));
  if (parent < 0 || !nodes_[static_cast<size_t>(parent)].dir) {
    throw std::runtime_error("power-loss replay: no directory holds '" + path + "'");
  }
  return parent;
}

int Replay::node_of_ino(uint64_t ino, size_t index) const {
  auto it = by_ino_.find(ino);
  if (it == by_ino_.end()) {
    throw std::runtime_error("power-loss replay: operation " + std::to_string(index) + " is on inode " +
                             std::to_string(ino) + ", which the trace never opened or created");
  }
  return it->second;
}

void Replay::sync_node(Node& n) {
  if (n.dir) {
    n.durable_entries = n.entries;
    n.pending_changes.clear();
  } else {
    n.durable = n.current;
    n.pending.clear();
  }
}

void Replay::apply(const Op& op, size_t index) {
  switch (op.kind) {
    case Op::root:
      root_ = new_node(true);
      by_ino_[op.ino] = root_;
      return;
    case Op::base_dir:
    case Op::base_file: {
      std::string leaf;
      const int parent = parent_of(op.path, leaf);
      const int n = new_node(op.kind == Op::base_dir);
      nodes_[static_cast<size_t>(n)].durable = nodes_[static_cast<size_t>(n)].current = op.data;
      nodes_[static_cast<size_t>(parent)].entries[leaf] = n;
      nodes_[static_cast<size_t>(parent)].durable_entries[leaf] = n;
      by_ino_[op.ino] = n;
      return;
    }
    case Op::open:
    case Op::mkdir: {
      const bool created = op.kind == Op::mkdir || op.flags.find('c') != std::string::npos;
      if (op.path.empty()) {  // the root itself
        by_ino_[op.ino] = root_;
        return;
      }
      if (created) {
        std::string leaf;
        const int parent = parent_of(op.path, leaf);
        const int n = new_node(op.kind == Op::mkdir || op.flags.find('d') != std::string::npos);
        by_ino_[op.ino] = n;
        Node& p = nodes_[static_cast<size_t>(parent)];
        p.entries[leaf] = n;
        p.pending_changes.push_back({DirChange::link, leaf, "", n});
      } else {
        const int n = lookup(op.path);
        if (n < 0) throw std::runtime_error("power-loss replay: operation " + std::to_string(index) + " opens '" + op.path + "', which the replay does not hold");
        by_ino_[op.ino] = n;
      }
      if (op.flags.find('t') != std::string::npos) {
        Node& f = nodes_[static_cast<size_t>(node_of_ino(op.ino, index))];
        f.pending.push_back({true, 0, "", 0});
        f.current.clear();
      }
      return;
    }
    case Op::write: {
      Node& f = nodes_[static_cast<size_t>(node_of_ino(op.ino, index))];
      f.pending.push_back({false, op.offset, op.data, 0});
      apply_pending(f.current, op.data, op.offset);
      return;
    }
    case Op::trunc: {
      Node& f = nodes_[static_cast<size_t>(node_of_ino(op.ino, index))];
      f.pending.push_back({true, 0, "", op.length});
      f.current.resize(op.length, '\0');
      return;
    }
    case Op::fsync:
    case Op::fdatasync:
      sync_node(nodes_[static_cast<size_t>(node_of_ino(op.ino, index))]);
      return;
    case Op::sync:
      for (Node& n : nodes_) sync_node(n);
      return;
    case Op::rename: {
      std::string from_leaf, to_leaf;
      const int from = parent_of(op.path, from_leaf);
      const int to = parent_of(op.path2, to_leaf);
      const int n = lookup(op.path);
      if (n < 0) throw std::runtime_error("power-loss replay: rename of '" + op.path + "', which the replay does not hold");
      if (!nodes_[static_cast<size_t>(n)].dir) {
        // The file it replaces is the old version (from before the trace, or never renamed).
        const int old = lookup(op.path2);
        if (old >= 0 && !nodes_[static_cast<size_t>(old)].dir) versions_[op.path2].insert(nodes_[static_cast<size_t>(old)].current);
        versions_[op.path2].insert(nodes_[static_cast<size_t>(n)].current);
      }
      Node& f = nodes_[static_cast<size_t>(from)];
      if (from == to) {
        f.entries.erase(from_leaf);
        f.entries[to_leaf] = n;
        f.pending_changes.push_back({DirChange::rename, from_leaf, to_leaf, n});
      } else {  // two directories, each durable on its own sync
        f.entries.erase(from_leaf);
        f.pending_changes.push_back({DirChange::unlink, from_leaf, "", -1});
        Node& t = nodes_[static_cast<size_t>(to)];
        t.entries[to_leaf] = n;
        t.pending_changes.push_back({DirChange::link, to_leaf, "", n});
      }
      return;
    }
    case Op::unlink:
    case Op::rmdir: {
      std::string leaf;
      Node& p = nodes_[static_cast<size_t>(parent_of(op.path, leaf))];
      p.entries.erase(leaf);
      p.pending_changes.push_back({DirChange::unlink, leaf, "", -1});
      return;
    }
    case Op::close:
      return;
  }
}

void Replay::advance_to(size_t end) {
  if (end < applied_) throw std::logic_error("power-loss replay goes forward only");
  for (; applied_ < end && applied_ < ops_.size(); ++applied_) apply(ops_[applied_], applied_);
}

bool Replay::current_data(const std::string& path, std::string& data) const {
  const int n = lookup(path);
  if (n < 0 || nodes_[static_cast<size_t>(n)].dir) return false;
  data = nodes_[static_cast<size_t>(n)].current;
  return true;
}

bool Replay::durable_data(const std::string& path, std::string& data) const {
  const int n = lookup(path);
  if (n < 0 || nodes_[static_cast<size_t>(n)].dir) return false;
  data = nodes_[static_cast<size_t>(n)].durable;
  return true;
}

bool Replay::durably_named(const std::string& path, std::string& data) const {
  int at = root_;
  std::istringstream in(path);
  for (std::string part; std::getline(in, part, '/');) {
    if (part.empty()) continue;
    if (at < 0 || !nodes_[static_cast<size_t>(at)].dir) return false;
    const auto& e = nodes_[static_cast<size_t>(at)].durable_entries;
    auto it = e.find(part);
    if (it == e.end()) return false;
    at = it->second;
  }
  if (at < 0 || nodes_[static_cast<size_t>(at)].dir) return false;
  data = nodes_[static_cast<size_t>(at)].durable;
  return true;
}

StateInfo Replay::build(const std::filesystem::path& out, Cut cut, std::mt19937& rng) const {
  StateInfo info;
  std::vector<std::map<std::string, int>> entries(nodes_.size());
  std::vector<std::string> contents(nodes_.size());
  auto pick = [&](size_t n) {  // how many of n pending changes reached the disk
    if (cut == Cut::worst || n == 0) return size_t{0};
    return std::uniform_int_distribution<size_t>(0, n)(rng);
  };
  for (size_t i = 0; i < nodes_.size(); ++i) {
    const Node& n = nodes_[i];
    if (n.dir) {
      std::map<std::string, int> e = n.durable_entries;
      const size_t kept = pick(n.pending_changes.size());
      for (size_t k = 0; k < kept; ++k) {
        const DirChange& c = n.pending_changes[k];
        if (c.kind == DirChange::link) e[c.name] = c.node;
        if (c.kind == DirChange::unlink) e.erase(c.name);
        if (c.kind == DirChange::rename) {
          e.erase(c.name);
          e[c.name2] = c.node;
        }
      }
      info.entry_changes_lost += n.pending_changes.size() - kept;
      entries[i] = std::move(e);
    } else {
      std::string content = n.durable;
      const size_t kept = pick(n.pending.size());
      for (size_t k = 0; k < kept; ++k) {
        const Pending& p = n.pending[k];
        if (p.truncate) {
          content.resize(p.length, '\0');
        } else {
          apply_pending(content, p.data, p.offset);
        }
      }
      size_t lost_from = kept;
      if (kept < n.pending.size() && !n.pending[kept].truncate && cut == Cut::random && !n.pending[kept].data.empty()) {
        const Pending& p = n.pending[kept];
        const size_t length = std::uniform_int_distribution<size_t>(0, p.data.size() - 1)(rng);
        const bool zeros = std::uniform_int_distribution<int>(0, 3)(rng) == 0;
        apply_pending(content, zeros ? std::string(length, '\0') : p.data.substr(0, length), p.offset);
        ++(zeros ? info.writes_zeroed : info.writes_torn);
        ++lost_from;
      }
      for (size_t k = lost_from; k < n.pending.size(); ++k) info.writes_lost += !n.pending[k].truncate;
      contents[i] = std::move(content);
    }
  }
  std::filesystem::create_directory(out);
  std::set<int> seen;
  write_tree(out, root_, entries, contents, seen);
  return info;
}

void Replay::write_tree(const std::filesystem::path& out, int dir, const std::vector<std::map<std::string, int>>& entries,
                        const std::vector<std::string>& contents, std::set<int>& seen) const {
  if (!seen.insert(dir).second) return;  // a directory linked twice (a rename half made durable)
  for (const auto& [name, node] : entries[static_cast<size_t>(dir)]) {
    const std::filesystem::path p = out / name;
    if (nodes_[static_cast<size_t>(node)].dir) {
      std::filesystem::create_directory(p);
      write_tree(p, node, entries, contents, seen);
    } else {
      std::ofstream f(p, std::ios::binary);
      f << contents[static_cast<size_t>(node)];
      if (!f) throw std::runtime_error("power-loss replay: cannot write '" + p.string() + "'");
    }
  }
}

}  // namespace goniocal::testing::power_loss
