// RigLink: connection state machine, reader thread, request/response matching, events.
//
//   disconnected --port opened--> handshaking --LINK_RESET_ACK--> identifying --IDENTIFY ok--> ready
//   any --port vanished / link failed--> disconnected (reconnect) or closed (no reconnect)
//   identifying --other protocol major or another MCU--> incompatible (final)
#include "link/rig_link.h"

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <map>
#include <mutex>
#include <random>
#include <thread>

#include "io/verbosity.h"

namespace goniocal::link {
namespace {

using Clock = std::chrono::steady_clock;
constexpr size_t max_queued_events = 4096;
constexpr uint8_t window_size = 4;

enum class Connection { disconnected, handshaking, identifying, ready, incompatible, closed };

// A command the message table marks idempotent may be sent again after a lost link.
bool is_query(uint8_t type) {
  const gp_message_desc* desc = gp_find_message(type);
  return desc != nullptr && desc->kind == GP_KIND_COMMAND && desc->idempotent != 0;
}

// Decodes an event by its layout in the message table into the EventData alternative whose
// struct has that layout; false for an unknown type or a short payload (a newer firmware).
template <size_t I = 0>
bool decode_event(const gp_layout* layout, const uint8_t* payload, size_t len, EventData& out) {
  if constexpr (I < std::variant_size_v<EventData>) {
    using T = std::variant_alternative_t<I, EventData>;
    if (layout != &gp_layout_of<T>()) return decode_event<I + 1>(layout, payload, len, out);
    T value{};
    if (gp_decode(layout, payload, len, &value) != GP_STATUS_OK) return false;
    out = value;
    return true;
  } else {
    return false;
  }
}

ErrorKind kind_for_status(uint8_t status) {
  switch (status) {
    case GP_STATUS_FAULT_ACTIVE:
    case GP_STATUS_NOT_HOMED: return ErrorKind::rig_fault;  // a rig condition a person resolves, not bad data
    case GP_STATUS_UNKNOWN_MESSAGE:
    case GP_STATUS_NOT_SUPPORTED: return ErrorKind::incompatible;
    case GP_STATUS_INTERNAL: return ErrorKind::internal;
    default: return ErrorKind::bad_input;
  }
}

struct Pending {
  uint8_t type = 0;
  bool done = false;
  bool lost = false;
  Reply reply;
};

}  // namespace

CommandRefused::CommandRefused(uint8_t command, uint8_t status, uint8_t bad_field, const std::string& message)
    : Error(kind_for_status(status), message), command_(command), status_(status), bad_field_(bad_field) {}

std::function<bool(const Event&)> is_type(uint8_t type) {
  return [type](const Event& e) { return e.type == type; };
}

struct RigLink::State {
  std::string port;
  LinkOptions options;
  Clock::time_point epoch = Clock::now();

  mutable std::mutex mutex;
  std::condition_variable changed;  // connection, replies, window space, events
  std::unique_ptr<transport::Transport> transport;
  gp_link link{};
  gp_tx_slot slots[window_size]{};
  Connection connection = Connection::disconnected;
  std::string problem;  // why the connection is not ready (for error messages)
  std::string tx_error;  // a write that failed inside the C callback
  uint32_t session = 0;
  std::random_device nonce_source;
  uint32_t nonce_counter = 0;
  int sessions = 0;
  int reconnects = 0;
  std::map<uint8_t, Pending*> pending;  // by the command frame's seq, current session only
  std::optional<uint8_t> identify_seq;  // the reader's own IDENTIFY after a handshake
  std::optional<gp_identify_reply> identity;
  std::vector<std::string> warnings;  // each said once (on_warning or stderr)
  std::deque<Event> events;
  std::vector<Event> to_dispatch;
  std::map<int, std::function<void(const Event&)>> subscribers;
  std::mutex subscribers_mutex;
  int next_subscriber = 1;
  Clock::time_point last_heartbeat{};
  uint32_t heartbeats_sent = 0;
  std::atomic<bool> stopping{false};
  std::thread reader;

  uint32_t now_ms() const {
    return static_cast<uint32_t>(
        std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - epoch).count());
  }

  // ---- called with the mutex held ----

  void init_endpoint() {
    gp_link_config config{};
    config.tx = [](void* user, const uint8_t* bytes, size_t len) {
      auto* self = static_cast<State*>(user);
      if (!self->transport || !self->tx_error.empty()) return;
      try {
        self->transport->write({bytes, len});
      } catch (const Error& e) {
        self->tx_error = e.what();  // no exception may cross the C library
      }
    };
    config.deliver = [](void* user, uint8_t type, uint8_t, const uint8_t* payload, size_t len) {
      static_cast<State*>(user)->on_message(type, payload, len);
    };
    config.on_state = [](void* user, gp_link_state s) { static_cast<State*>(user)->on_link_state(s); };
    config.user = this;
    config.tx_slots = slots;
    config.tx_slot_count = window_size;
    config.retransmit_timeout_ms = static_cast<uint32_t>(options.retransmit_timeout.count());
    config.max_retransmits = options.max_retransmits;
    gp_link_init(&link, &config);
  }

  void start_handshake() {
    ++session;
    fail_pending();
    identify_seq.reset();
    connection = Connection::handshaking;
    // A random nonce: the MCU must see a new value even from a new host process.
    gp_link_connect(&link, nonce_source() + ++nonce_counter, now_ms());
    changed.notify_all();
  }

  void on_link_state(gp_link_state s) {
    if (s == GP_LINK_UP && connection == Connection::handshaking) {
      ++sessions;
      connection = Connection::identifying;
      uint8_t seq = 0;
      if (gp_link_send(&link, GP_MSG_IDENTIFY, nullptr, 0, now_ms(), &seq) == GP_SEND_OK) identify_seq = seq;
    } else if (s == GP_LINK_UP && connection != Connection::handshaking) {
      // The peer restarted the session on its own: our sequence state is new too.
      fail_pending();
    } else if (s == GP_LINK_FAILED) {
      lose("no acknowledgement from the rig after " + std::to_string(options.max_retransmits) +
           " retransmissions");
    }
  }

  void on_message(uint8_t type, const uint8_t* payload, size_t len) {
    if ((type & GP_RESPONSE_BIT) != 0) {
      gp_response_header header{};
      if (gp_decode(&gp_response_header_layout, payload, len, &header) != GP_STATUS_OK) return;
      const size_t head = gp_layout_wire_size(&gp_response_header_layout);
      if (identify_seq && header.request_seq == *identify_seq && type == (GP_MSG_IDENTIFY | GP_RESPONSE_BIT)) {
        identify_seq.reset();
        on_identify(header, payload + head, len - head);
        return;
      }
      auto it = pending.find(header.request_seq);
      if (it == pending.end() || (it->second->type | GP_RESPONSE_BIT) != type) return;
      Pending* p = it->second;
      p->reply.status = header.status;
      p->reply.bad_field = header.bad_field;
      p->reply.body.assign(payload + head, payload + len);
      p->done = true;
      pending.erase(it);
      changed.notify_all();
      return;
    }
    Event event;
    event.type = type;
    const gp_message_desc* desc = gp_find_message(type);
    const bool ok = desc != nullptr && desc->kind == GP_KIND_EVENT &&
                    decode_event(desc->request, payload, len, event.data);
    if (!ok) return;  // unknown or short event: a newer firmware; ignore it
    to_dispatch.push_back(event);  // to the subscribers, then to the queue (the reader loop)
  }

  void on_identify(const gp_response_header& header, const uint8_t* body, size_t len) {
    gp_identify_reply id{};
    // Any 1.x IDENTIFY: the fields of 1.0 at least; later ones only if this peer sends them.
    if (header.status != GP_STATUS_OK ||
        gp_decode_for_minor(&gp_identify_reply_layout, 0, body, len, &id, nullptr) != GP_STATUS_OK) {
      lose("the rig answered IDENTIFY with '" + std::string(gp_status_name(header.status)) + "'");
      return;
    }
    if (id.protocol_major != GP_PROTOCOL_VERSION_MAJOR) {
      give_up("the rig at " + port + " speaks protocol version " + std::to_string(id.protocol_major) + "." +
              std::to_string(id.protocol_minor) + ", this host speaks " +
              std::to_string(GP_PROTOCOL_VERSION_MAJOR) + "." + std::to_string(GP_PROTOCOL_VERSION_MINOR) +
              " (update the firmware or the host)");
      return;
    }
    if (identity && std::memcmp(identity->mcu_id, id.mcu_id, sizeof id.mcu_id) != 0) {
      give_up("a different rig (MCU id changed) appeared on " + port + " after reconnecting");
      return;
    }
    identity = id;
    note_differences(id);
    connection = Connection::ready;
    problem.clear();
    changed.notify_all();
  }

  // SPEC.md 7: an older minor version or another message table is compatible; say so once.
  void note_differences(const gp_identify_reply& id) {
    const std::string versions = "the rig at " + port + " speaks protocol " + std::to_string(id.protocol_major) +
                                 "." + std::to_string(id.protocol_minor) + ", this host " +
                                 std::to_string(GP_PROTOCOL_VERSION_MAJOR) + "." +
                                 std::to_string(GP_PROTOCOL_VERSION_MINOR);
    if (id.protocol_minor < GP_PROTOCOL_VERSION_MINOR) {
      warn(versions + ": it reports no axis targets, no link window and fewer link counters (update the firmware)");
    }
    if (id.message_table_hash != gp_message_table_hash()) {
      char hashes[80];
      std::snprintf(hashes, sizeof hashes, "0x%08X, this host's 0x%08X", static_cast<unsigned>(id.message_table_hash),
                    static_cast<unsigned>(gp_message_table_hash()));
      warn("the rig at " + port + " has another message table (hash " + hashes + "; " +
           (id.protocol_minor == GP_PROTOCOL_VERSION_MINOR ? versions + "): the two builds differ"
                                                           : versions + ")"));
    }
  }

  void warn(const std::string& text) {
    if (std::find(warnings.begin(), warnings.end(), text) != warnings.end()) return;
    warnings.push_back(text);
    if (options.on_warning) {
      options.on_warning(text);
    } else {
      io::info("warning: %s", text.c_str());  // "goniocal: warning: ..." unless -q
    }
  }

  void fail_pending() {
    for (auto& [seq, p] : pending) p->lost = true;
    pending.clear();
    changed.notify_all();
  }

  void lose(const std::string& why) {
    problem = why;
    fail_pending();
    if (connection == Connection::incompatible) return;
    if (!options.reconnect) {
      connection = Connection::closed;
    } else if (transport) {
      start_handshake();  // the port is still there: restart the session
    } else {
      connection = Connection::disconnected;
    }
    changed.notify_all();
  }

  void give_up(const std::string& why) {
    problem = why;
    connection = Connection::incompatible;
    fail_pending();
    changed.notify_all();
  }

  void port_vanished(const std::string& why) {
    transport.reset();
    problem = why;
    fail_pending();
    if (connection != Connection::incompatible) {
      connection = options.reconnect ? Connection::disconnected : Connection::closed;
    }
    changed.notify_all();
  }

  // ---- the reader thread ----

  void try_reopen() {
    std::unique_ptr<transport::Transport> t;
    try {
      t = transport::open_transport(port, options.serial);
    } catch (const Error& e) {
      std::lock_guard lock(mutex);
      problem = e.what();
      return;
    }
    std::lock_guard lock(mutex);
    transport = std::move(t);
    ++reconnects;
    start_handshake();  // the endpoint keeps its counters; the decoder resyncs on the next frame
  }

  void run() {
    std::vector<uint8_t> buffer(512);
    auto last_reopen = Clock::now() - options.reconnect_interval;
    while (!stopping) {
      transport::Transport* t = nullptr;
      Connection c;
      {
        std::lock_guard lock(mutex);
        t = transport.get();
        c = connection;
      }
      if (c == Connection::closed || c == Connection::incompatible) {
        std::unique_lock lock(mutex);
        changed.wait_for(lock, std::chrono::milliseconds(50));
        continue;
      }
      if (t == nullptr) {
        if (Clock::now() - last_reopen >= options.reconnect_interval) {
          last_reopen = Clock::now();
          try_reopen();
        } else {
          std::this_thread::sleep_for(std::chrono::milliseconds(10));
        }
        continue;
      }
      size_t n = 0;
      std::string vanished;
      try {
        n = t->read(buffer, std::chrono::milliseconds(5));
      } catch (const Error& e) {
        vanished = e.what();
      }
      std::vector<Event> dispatch;
      {
        std::lock_guard lock(mutex);
        if (!vanished.empty()) {
          port_vanished(vanished);
          continue;
        }
        if (n > 0) gp_link_receive(&link, buffer.data(), n, now_ms());
        gp_link_poll(&link, now_ms());
        send_heartbeat_when_due();
        if (!tx_error.empty()) {
          std::string why = tx_error;
          tx_error.clear();
          port_vanished(why);
        }
        if (n > 0) changed.notify_all();  // acks may have freed window slots
        dispatch.swap(to_dispatch);
      }
      if (!dispatch.empty()) {
        // Subscribers first: whoever waits on the queue for an event finds that every
        // subscriber has already seen it (the run loop's frame accounting relies on it).
        {
          std::lock_guard lock(subscribers_mutex);
          for (const Event& e : dispatch) {
            for (auto& [id, handler] : subscribers) handler(e);
          }
        }
        std::lock_guard lock(mutex);
        for (Event& e : dispatch) {
          events.push_back(std::move(e));
          if (events.size() > max_queued_events) events.pop_front();
        }
        changed.notify_all();
      }
    }
  }

  // The reply is not awaited: no pending entry matches it, so it is dropped on arrival.
  void send_heartbeat_when_due() {
    if (options.heartbeat_interval.count() <= 0 || connection != Connection::ready) return;
    const auto now = Clock::now();
    if (now - last_heartbeat < options.heartbeat_interval) return;
    uint8_t token[4];
    gp_put_u32(token, ++heartbeats_sent);
    if (gp_link_send(&link, GP_MSG_HEARTBEAT, token, sizeof token, now_ms(), nullptr) == GP_SEND_OK) {
      last_heartbeat = now;
    }
  }

  std::string counters_text() const {
    const gp_link_counters& c = link.counters;
    return std::to_string(c.frames_received) + " good frames, " + std::to_string(c.crc_errors) +
           " CRC errors, " + std::to_string(c.framing_errors) + " framing errors, " +
           std::to_string(c.retransmits) + " retransmits";
  }

  // Why open() failed, from what the endpoint saw.
  Error connect_failure() const {
    if (connection == Connection::incompatible) return Error(ErrorKind::incompatible, problem);
    const gp_link_counters& c = link.counters;
    if (c.version_errors > 0) {
      return Error(ErrorKind::incompatible,
                   "the rig at " + port + " speaks protocol version " + std::to_string(link.last_bad_version) +
                       ", this host speaks " + std::to_string(GP_PROTOCOL_VERSION_MAJOR));
    }
    if (c.frames_received == 0 && c.crc_errors + c.framing_errors > 0) {
      return Error(ErrorKind::communication,
                   "the device at " + port + " answers garbage, not the goniocal protocol (" +
                       counters_text() + "; wrong baud rate or not a goniocal rig?)");
    }
    if (!transport) return Error(ErrorKind::device, problem.empty() ? port + " vanished" : problem);
    return Error(ErrorKind::communication,
                 "no answer from the rig at " + port + " within " +
                     std::to_string(options.connect_timeout.count()) + " ms (" + counters_text() + ")");
  }
};

RigLink::RigLink(std::unique_ptr<State> state) : state_(std::move(state)) {}

RigLink::~RigLink() {
  state_->stopping = true;
  state_->changed.notify_all();
  if (state_->reader.joinable()) state_->reader.join();
}

std::unique_ptr<RigLink> RigLink::open(const std::string& port, const LinkOptions& options) {
  auto state = std::make_unique<State>();
  state->port = port;
  state->options = options;
  state->transport = transport::open_transport(port, options.serial);  // throws device errors
  State& s = *state;
  {
    std::lock_guard lock(s.mutex);
    s.init_endpoint();
    s.start_handshake();
  }
  std::unique_ptr<RigLink> rig(new RigLink(std::move(state)));
  s.reader = std::thread([&s] { s.run(); });
  std::unique_lock lock(s.mutex);
  bool settled = s.changed.wait_for(lock, options.connect_timeout, [&s] {
    return s.connection == Connection::ready || s.connection == Connection::incompatible ||
           s.connection == Connection::closed;
  });
  if (!settled || s.connection != Connection::ready) {
    Error failure = s.connect_failure();
    lock.unlock();
    rig.reset();  // stops the reader thread
    throw failure;
  }
  return rig;
}

const std::string& RigLink::port() const { return state_->port; }

void RigLink::remember_identity(const gp_identify_reply& id) {
  std::lock_guard lock(state_->mutex);
  state_->identity = id;
}

gp_identify_reply RigLink::identity() const {
  std::lock_guard lock(state_->mutex);
  return state_->identity.value_or(gp_identify_reply{});
}

Reply RigLink::request(uint8_t type, std::span<const uint8_t> payload) {
  State& s = *state_;
  const std::string name = gp_message_name(type);
  const int attempts = is_query(type) ? std::max(1, s.options.query_attempts) : 1;
  std::unique_lock lock(s.mutex);
  for (int attempt = 1;; ++attempt) {
    const auto deadline = Clock::now() + s.options.request_timeout;
    Pending p;
    p.type = type;
    uint8_t seq = 0;
    // Wait for a session with room in the window, then send.
    for (;;) {
      if (s.connection == Connection::incompatible) throw Error(ErrorKind::incompatible, s.problem);
      if (s.connection == Connection::closed) {
        throw Error(ErrorKind::communication, "link to " + s.port + " is closed: " + s.problem);
      }
      if (s.connection == Connection::ready) {
        gp_send_result r = gp_link_send(&s.link, type, payload.data(), payload.size(), s.now_ms(), &seq);
        if (r == GP_SEND_OK) break;
        if (r == GP_SEND_TOO_LONG) throw Error(ErrorKind::internal, name + ": payload too long");
      }
      if (s.changed.wait_until(lock, deadline) == std::cv_status::timeout && Clock::now() >= deadline) {
        throw Error(ErrorKind::communication, "cannot send " + name + " to " + s.port +
                                                  ": the link is not up (" +
                                                  (s.problem.empty() ? "connecting" : s.problem) + ")");
      }
    }
    s.pending[seq] = &p;
    bool finished = s.changed.wait_until(lock, deadline, [&p] { return p.done || p.lost; });
    if (p.done) return p.reply;
    if (!finished) {
      auto it = s.pending.find(seq);
      if (it != s.pending.end() && it->second == &p) s.pending.erase(it);
      throw Error(ErrorKind::communication, "no reply to " + name + " from " + s.port + " within " +
                                                std::to_string(s.options.request_timeout.count()) + " ms (" +
                                                s.counters_text() + ")");
    }
    // Lost with the link. Queries are safe to repeat; commands may have executed.
    if (attempt >= attempts) {
      throw Error(ErrorKind::communication,
                  "link to " + s.port + " lost while waiting for the reply to " + name +
                      (is_query(type) ? "" : " (it may or may not have executed)") + ": " + s.problem);
    }
  }
}

int RigLink::subscribe(std::function<void(const Event&)> handler) {
  std::lock_guard lock(state_->subscribers_mutex);
  int id = state_->next_subscriber++;
  state_->subscribers[id] = std::move(handler);
  return id;
}

void RigLink::unsubscribe(int id) {
  std::lock_guard lock(state_->subscribers_mutex);
  state_->subscribers.erase(id);
}

std::optional<Event> RigLink::wait_event(const std::function<bool(const Event&)>& match,
                                         std::chrono::milliseconds timeout) {
  State& s = *state_;
  std::unique_lock lock(s.mutex);
  const auto deadline = Clock::now() + timeout;
  for (;;) {
    for (auto it = s.events.begin(); it != s.events.end(); ++it) {
      if (match(*it)) {
        Event e = *it;
        s.events.erase(it);
        return e;
      }
    }
    if (s.changed.wait_until(lock, deadline) == std::cv_status::timeout) return std::nullopt;
  }
}

void RigLink::clear_events() {
  std::lock_guard lock(state_->mutex);
  state_->events.clear();
}

std::vector<std::string> RigLink::warnings() const {
  std::lock_guard lock(state_->mutex);
  return state_->warnings;
}

LinkHealth RigLink::health() const {
  std::lock_guard lock(state_->mutex);
  LinkHealth h;
  h.host = state_->link.counters;
  h.sessions = state_->sessions;
  h.reconnects = state_->reconnects;
  h.connected = state_->connection == Connection::ready;
  return h;
}

}  // namespace goniocal::link
