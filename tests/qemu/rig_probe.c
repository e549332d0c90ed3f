/* qemu_rig_probe: talks to a firmware image booted in QEMU over TCP (QEMU's socket chardev on
 * USART1) with the real protocol library, and checks IDENTIFY and GET_STATUS against the image's
 * own version record (whose size and CRC stamps it checks first).
 *
 *   qemu_rig_probe --port N --image image.bin [--garbage BYTES] [--try-move] [--reconnect]
 *                  [--random-commands N] [--expect-no-link-ms MS] [--timeout-ms MS]
 *
 * --garbage sends that many pseudo-random bytes once the session is up (bytes sent while the
 * guest still boots are dropped by the USART, as on the chip), so the firmware must resynchronise
 * before it can answer. --try-move also sends a MOVE, which an unhomed rig must refuse with
 * NOT_HOMED. --reconnect closes the connection and runs the exchange again on a new one and a new
 * link session. --random-commands N then sends N well-framed commands of random types with random
 * payloads, each of which must be answered, and checks the MCU did not restart. --expect-no-link-ms MS inverts the check for an image that must not run: pass
 * when no session comes up within MS. Exit 0 when every check passes, 1 with a message naming the failed check. */
#define _POSIX_C_SOURCE 200809L
#include <arpa/inet.h>
#include <errno.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <stddef.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "build_info.h"
#include "goniocal/protocol/link.h"
#include "goniocal/protocol/messages.h"
#include "goniocal/protocol/wire.h"

enum { WINDOW = 4, REPLY_FLAG = 0x80 };

typedef struct {
  int fd;
  gp_link link;
  gp_tx_slot slots[WINDOW];
  uint8_t awaited_type; /* reply type we wait for, 0 = none */
  uint8_t reply[GP_MAX_PAYLOAD];
  size_t reply_len;
  int reply_ready;
} probe;

static void fail(const char *format, ...) {
  va_list args;
  va_start(args, format);
  fputs("qemu_rig_probe: ", stderr);
  vfprintf(stderr, format, args);
  fputc('\n', stderr);
  va_end(args);
  exit(1);
}

static uint32_t now_ms(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (uint32_t)((uint64_t)ts.tv_sec * 1000u + (uint64_t)ts.tv_nsec / 1000000u);
}

static void send_all(int fd, const uint8_t *bytes, size_t len) {
  while (len > 0) {
    ssize_t sent = send(fd, bytes, len, MSG_NOSIGNAL);
    if (sent < 0 && errno == EINTR) continue;
    if (sent <= 0) fail("sending to QEMU failed: %s", strerror(errno));
    bytes += sent;
    len -= (size_t)sent;
  }
}

static void on_tx(void *user, const uint8_t *bytes, size_t len) {
  send_all(((probe *)user)->fd, bytes, len);
}

static void on_deliver(void *user, uint8_t type, uint8_t seq, const uint8_t *payload, size_t len) {
  (void)seq;
  probe *p = user;
  if (type != p->awaited_type) return; /* events and stray replies are not what this test asks */
  memcpy(p->reply, payload, len);
  p->reply_len = len;
  p->reply_ready = 1;
}

/* Runs the link until cond(p) holds or the deadline passes. */
static void run_until(probe *p, int (*cond)(const probe *), uint32_t deadline, const char *what) {
  while (!cond(p)) {
    const uint32_t now = now_ms();
    if ((int32_t)(deadline - now) <= 0) {
      const gp_link_counters *c = gp_link_get_counters(&p->link);
      fail("timed out waiting for %s (host link: %u frames received, %u sent, %u CRC errors, "
           "%u framing errors, %u retransmits, %u duplicates, %u in flight)",
           what, c->frames_received, c->frames_sent, c->crc_errors, c->framing_errors,
           c->retransmits, c->duplicates, gp_link_in_flight(&p->link));
    }
    if (gp_link_get_state(&p->link) == GP_LINK_FAILED) fail("link failed while waiting for %s", what);
    struct pollfd pfd = {p->fd, POLLIN, 0};
    int ready = poll(&pfd, 1, 10);
    if (ready < 0 && errno != EINTR) fail("poll: %s", strerror(errno));
    if (ready > 0) {
      uint8_t buffer[512];
      ssize_t got = recv(p->fd, buffer, sizeof buffer, 0);
      if (got == 0) fail("QEMU closed the connection while waiting for %s", what);
      if (got < 0 && errno != EINTR) fail("recv: %s", strerror(errno));
      if (got > 0) gp_link_receive(&p->link, buffer, (size_t)got, now_ms());
    }
    gp_link_poll(&p->link, now_ms());
  }
}

static int link_up(const probe *p) { return gp_link_get_state(&p->link) == GP_LINK_UP; }
static int reply_ready(const probe *p) { return p->reply_ready; }

/* Sends one command frame and waits for the reply to it; returns its header. The body, when
 * body_layout is given and the status is OK, is decoded into body. */
static gp_response_header exchange(probe *p, uint8_t type, const uint8_t *payload, size_t len,
                                   const gp_layout *body_layout, void *body, uint32_t deadline) {
  p->awaited_type = (uint8_t)(type | REPLY_FLAG);
  p->reply_ready = 0;
  uint8_t seq = 0;
  if (gp_link_send(&p->link, type, payload, len, now_ms(), &seq) != GP_SEND_OK) {
    fail("could not send %s", gp_message_name(type));
  }
  run_until(p, reply_ready, deadline, gp_message_name(p->awaited_type));
  gp_response_header header;
  if (gp_decode_response(p->reply, p->reply_len, &header, body_layout, body) != GP_STATUS_OK) {
    fail("%s: reply of %zu bytes does not decode", gp_message_name(type), p->reply_len);
  }
  if (header.request_seq != seq) {
    fail("%s reply answers seq %u, the request was seq %u", gp_message_name(type),
         header.request_seq, seq);
  }
  return header;
}

/* Sends one command and waits for its reply, which must carry expected_status. */
static void request(probe *p, uint8_t type, const gp_layout *request_layout, const void *request_body,
                    const gp_layout *body_layout, void *body, gp_status expected_status,
                    uint32_t deadline) {
  uint8_t payload[GP_MAX_PAYLOAD];
  const size_t payload_len =
      request_layout ? gp_encode(request_layout, request_body, payload, sizeof payload) : 0;
  const gp_response_header header =
      exchange(p, type, payload, payload_len, body_layout, body, deadline);
  if (header.status != expected_status) {
    fail("%s answered status %s, expected %s", gp_message_name(type),
         gp_status_name(header.status), gp_status_name(expected_status));
  }
}

/* Text fields of IDENTIFY are 16 bytes, NUL-padded, with no NUL when full. */
static void expect_text(const char *field, const char *got, size_t got_size, const char *want) {
  char got_text[GP_TEXT_FIELD_SIZE + 1] = {0};
  memcpy(got_text, got, got_size < GP_TEXT_FIELD_SIZE ? got_size : GP_TEXT_FIELD_SIZE);
  if (strncmp(got_text, want, GP_TEXT_FIELD_SIZE) != 0) {
    fail("IDENTIFY %s is \"%s\", the image's version record says \"%s\"", field, got_text, want);
  }
}

/* Reads the image's version record and checks its stamps with the protocol library's CRC (the
 * routine the firmware's own boot check uses; the stamping tool uses an independent one). */
static build_info_record read_record(const char *image_path) {
  static uint8_t image[1024 * 1024];
  FILE *file = fopen(image_path, "rb");
  if (!file) fail("cannot open image %s: %s", image_path, strerror(errno));
  const size_t size = fread(image, 1, sizeof image, file);
  fclose(file);
  build_info_record record;
  if (size < BUILD_INFO_OFFSET + sizeof record) fail("%s is too short (%zu bytes)", image_path, size);
  memcpy(&record, image + BUILD_INFO_OFFSET, sizeof record); /* both sides little-endian */
  if (record.magic != BUILD_INFO_MAGIC) {
    fail("%s has no version record at offset 0x%x", image_path, BUILD_INFO_OFFSET);
  }
  if (gp_crc32(image + BUILD_INFO_OFFSET, offsetof(build_info_record, record_crc32)) !=
      record.record_crc32) {
    fail("%s: the version record's own CRC does not match", image_path);
  }
  if (record.image_size != size) {
    fail("%s is %zu bytes, its record says %u", image_path, size, record.image_size);
  }
  memset(image + BUILD_INFO_OFFSET + offsetof(build_info_record, image_crc32), 0, 4);
  memset(image + BUILD_INFO_OFFSET + offsetof(build_info_record, record_crc32), 0, 4);
  if (gp_crc32(image, size) != record.image_crc32) fail("%s: the image CRC does not match", image_path);
  return record;
}

static int connect_to(int port) {
  int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) fail("socket: %s", strerror(errno));
  struct sockaddr_in address = {0};
  address.sin_family = AF_INET;
  address.sin_port = htons((uint16_t)port);
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (connect(fd, (struct sockaddr *)&address, sizeof address) != 0) {
    fail("cannot connect to QEMU at 127.0.0.1:%d: %s", port, strerror(errno));
  }
  /* Frames are small: without TCP_NODELAY, Nagle's algorithm holds each one until the peer's
   * delayed ACK (~40 ms), which would dominate every request/response exchange. */
  const int no_delay = 1;
  if (setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &no_delay, sizeof no_delay) != 0) {
    fail("setsockopt(TCP_NODELAY): %s", strerror(errno));
  }
  return fd;
}

/* xorshift32: deterministic pseudo-random bytes (0x00 delimiters included). */
static uint8_t next_random(uint32_t *state) {
  *state ^= *state << 13;
  *state ^= *state >> 17;
  *state ^= *state << 5;
  return (uint8_t)*state;
}

static void send_garbage(int fd, long count) {
  uint32_t state = 0x2545F491u;
  uint8_t chunk[64];
  for (long sent = 0; sent < count;) {
    size_t n = 0;
    for (; n < sizeof chunk && sent < count; ++n, ++sent) chunk[n] = next_random(&state);
    send_all(fd, chunk, n);
  }
}

/* Well-framed commands with random types and payloads: every one must be answered (known types
 * with any status, unknown ones with UNKNOWN_MESSAGE). ENTER_BOOTLOADER is left out. */
static void send_random_commands(probe *p, long count, uint32_t deadline) {
  uint32_t state = 0x9E3779B9u;
  long unknown = 0;
  for (long i = 0; i < count; ++i) {
    const int known = next_random(&state) % 4u != 0u;
    uint8_t type = known ? (uint8_t)(GP_MSG_IDENTIFY + next_random(&state) % 10u) /* ..HEARTBEAT */
                         : (uint8_t)(0x20u + next_random(&state) % 0x20u);
    uint8_t payload[GP_MAX_PAYLOAD];
    const size_t len = next_random(&state) % 24u;
    for (size_t b = 0; b < len; ++b) payload[b] = next_random(&state);
    const gp_response_header header = exchange(p, type, payload, len, NULL, NULL, deadline);
    if (!known) {
      ++unknown;
      if (header.status != GP_STATUS_UNKNOWN_MESSAGE) {
        fail("unknown command 0x%02x answered %s, expected %s", type,
             gp_status_name(header.status), gp_status_name(GP_STATUS_UNKNOWN_MESSAGE));
      }
    }
  }
  printf("random commands: %ld answered (%ld of unknown types)\n", count, unknown);
}

typedef struct {
  int port;
  const char *image;
  long garbage;
  long timeout_ms;
  int try_move;
  int reconnect;
  long expect_no_link_ms; /* > 0: pass only if no session comes up within this time */
  long random_commands;   /* commands with random payloads after the checks */
} probe_options;

static probe_options parse_options(int argc, char **argv) {
  probe_options options = {0, NULL, 0, 20000, 0, 0, 0, 0};
  for (int i = 1; i < argc; ++i) {
    if (strcmp(argv[i], "--try-move") == 0) {
      options.try_move = 1;
      continue;
    }
    if (strcmp(argv[i], "--reconnect") == 0) {
      options.reconnect = 1;
      continue;
    }
    if (i + 1 >= argc) fail("option %s needs a value", argv[i]);
    const char *value = argv[++i];
    if (strcmp(argv[i - 1], "--port") == 0) options.port = atoi(value);
    else if (strcmp(argv[i - 1], "--image") == 0) options.image = value;
    else if (strcmp(argv[i - 1], "--garbage") == 0) options.garbage = atol(value);
    else if (strcmp(argv[i - 1], "--timeout-ms") == 0) options.timeout_ms = atol(value);
    else if (strcmp(argv[i - 1], "--expect-no-link-ms") == 0) options.expect_no_link_ms = atol(value);
    else if (strcmp(argv[i - 1], "--random-commands") == 0) options.random_commands = atol(value);
    else fail("unknown option %s", argv[i - 1]);
  }
  if (options.port <= 0 || options.port > 65535 || !options.image) {
    fail("usage: qemu_rig_probe --port N --image image.bin [--garbage BYTES] [--try-move] "
         "[--reconnect] [--random-commands N] [--expect-no-link-ms MS] [--timeout-ms MS]");
  }
  return options;
}

static void check_identify(const gp_identify_reply *identify, const build_info_record *record) {
  if (identify->protocol_major != GP_PROTOCOL_VERSION_MAJOR) {
    fail("IDENTIFY protocol %u.%u, this host speaks %u", identify->protocol_major,
         identify->protocol_minor, GP_PROTOCOL_VERSION_MAJOR);
  }
  if (identify->message_table_hash != gp_message_table_hash()) {
    fail("IDENTIFY message table hash 0x%08x differs from the host's 0x%08x",
         identify->message_table_hash, gp_message_table_hash());
  }
  if (identify->axis_count != GP_AXIS_COUNT) fail("IDENTIFY axis_count %u", identify->axis_count);
  /* The board image, not the emulator: it can enter the ROM bootloader and is no simulation. */
  const uint32_t caps = identify->capabilities;
  if ((caps & GP_CAP_EMULATED) || !(caps & GP_CAP_BOOTLOADER)) {
    fail("IDENTIFY capabilities 0x%08x: expected BOOTLOADER and not EMULATED", caps);
  }
  expect_text("firmware_version", identify->firmware_version, sizeof identify->firmware_version,
              record->firmware_version);
  expect_text("build_id", identify->build_id, sizeof identify->build_id, record->build_id);
  expect_text("board_name", identify->board_name, sizeof identify->board_name,
              record->board_name);
}

/* One TCP connection, one link session: handshake, IDENTIFY, GET_STATUS (and the options'
 * extras). Returns the MCU's uptime. */
static void open_link(probe *p, int port) {
  memset(p, 0, sizeof *p);
  p->fd = connect_to(port);
  gp_link_config config;
  memset(&config, 0, sizeof config); /* defaults: RTO, retransmits; the host never holds */
  config.tx = on_tx;
  config.deliver = on_deliver;
  config.user = p;
  config.tx_slots = p->slots;
  config.tx_slot_count = WINDOW;
  gp_link_init(&p->link, &config);
  gp_link_connect(&p->link, now_ms() ^ (uint32_t)getpid(), now_ms());
}

/* For an image that must not run: the connection is accepted (QEMU is up) but no LINK_RESET_ACK
 * comes back within wait_ms. */
static void expect_no_link(int port, long wait_ms) {
  static probe p;
  open_link(&p, port);
  const uint32_t until = now_ms() + (uint32_t)wait_ms;
  while ((int32_t)(until - now_ms()) > 0) {
    struct pollfd pfd = {p.fd, POLLIN, 0};
    if (poll(&pfd, 1, 10) > 0) {
      uint8_t buffer[512];
      ssize_t got = recv(p.fd, buffer, sizeof buffer, 0);
      if (got == 0) fail("QEMU closed the connection");
      if (got > 0) gp_link_receive(&p.link, buffer, (size_t)got, now_ms());
    }
    gp_link_poll(&p.link, now_ms());
    if (link_up(&p)) fail("the image answered LINK_RESET: it runs although it should not");
  }
  printf("no session within %ld ms, as expected\n", wait_ms);
  close(p.fd);
}

static uint64_t run_session(const probe_options *options, const build_info_record *record,
                            long garbage, uint32_t deadline) {
  static probe p; /* large (the transmit window); one session at a time */
  open_link(&p, options->port);
  run_until(&p, link_up, deadline, "the link to come up (LINK_RESET_ACK)");
  send_garbage(p.fd, garbage);

  gp_identify_reply identify;
  request(&p, GP_MSG_IDENTIFY, NULL, NULL, &gp_identify_reply_layout, &identify, GP_STATUS_OK,
          deadline);
  check_identify(&identify, record);

  gp_status_reply status;
  request(&p, GP_MSG_GET_STATUS, NULL, NULL, &gp_status_reply_layout, &status, GP_STATUS_OK,
          deadline);
  if (status.state != GP_STATE_UNHOMED) {
    fail("GET_STATUS state %s, expected %s (fault %s)", gp_state_name(status.state),
         gp_state_name(GP_STATE_UNHOMED), gp_fault_name(status.fault_cause));
  }
  for (unsigned axis = 0; axis < GP_AXIS_COUNT; ++axis) {
    if (status.axis_flags[axis] & GP_AXIS_HOMED) fail("axis %u reports homed after boot", axis);
  }
  if (status.uptime_ticks == 0) fail("GET_STATUS uptime is 0: the MCU clock does not run");
  if (garbage > 0 && status.framing_errors + status.crc_errors == 0) {
    fail("sent %ld garbage bytes but the MCU counted no framing or CRC error", garbage);
  }

  if (options->try_move) {
    /* The core refuses motion before homing; the image must say so over the wire. */
    gp_move_request move = {GP_AXIS_MASK_ALL, GP_MOVE_ABSOLUTE, 0, {1000, -1000}};
    request(&p, GP_MSG_MOVE, &gp_move_request_layout, &move, NULL, NULL, GP_STATUS_NOT_HOMED,
            deadline);
    printf("move before homing: refused with %s\n", gp_status_name(GP_STATUS_NOT_HOMED));
  }

  if (options->random_commands > 0) {
    send_random_commands(&p, options->random_commands, deadline);
    gp_status_reply after;
    request(&p, GP_MSG_GET_STATUS, NULL, NULL, &gp_status_reply_layout, &after, GP_STATUS_OK,
            deadline);
    if (after.uptime_ticks <= status.uptime_ticks) {
      fail("uptime went from %llu to %llu ticks: the MCU restarted during the random commands",
           (unsigned long long)status.uptime_ticks, (unsigned long long)after.uptime_ticks);
    }
    printf("after random commands: state %s, fault %s, still up\n", gp_state_name(after.state),
           gp_fault_name(after.fault_cause));
  }

  printf("identify: protocol %u.%u, firmware %.16s, build %.16s, board %.16s, tick %u Hz, "
         "table 0x%08x\n",
         identify.protocol_major, identify.protocol_minor, identify.firmware_version,
         identify.build_id, identify.board_name, identify.tick_hz, identify.message_table_hash);
  printf("status: state %s, uptime %llu ticks, crc errors %u, framing errors %u, "
         "duplicates %u (host retransmissions while the MCU was busy)\n",
         gp_state_name(status.state), (unsigned long long)status.uptime_ticks, status.crc_errors,
         status.framing_errors, status.duplicates);
  close(p.fd);
  return status.uptime_ticks;
}

int main(int argc, char **argv) {
  const probe_options options = parse_options(argc, argv);
  const build_info_record record = read_record(options.image);
  const uint32_t deadline = now_ms() + (uint32_t)options.timeout_ms;
  if (options.expect_no_link_ms > 0) {
    expect_no_link(options.port, options.expect_no_link_ms);
    return 0;
  }

  const uint64_t first_uptime = run_session(&options, &record, options.garbage, deadline);
  if (options.reconnect) {
    /* The host goes away mid-session and comes back on a new connection: the firmware must take
     * the new LINK_RESET as a new session, without rebooting (its uptime keeps counting). */
    const uint64_t second_uptime = run_session(&options, &record, 0, deadline);
    if (second_uptime <= first_uptime) {
      fail("uptime went from %llu to %llu ticks across the reconnect: the MCU restarted",
           (unsigned long long)first_uptime, (unsigned long long)second_uptime);
    }
    printf("reconnect: new session on the running firmware\n");
  }
  return 0;
}
