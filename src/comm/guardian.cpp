// SPDX-License-Identifier: GPL-3.0-or-later
// The guardian process (see guardian.hpp): the parent side that forks it and passes it port
// descriptors, and the child's loop, which uses only async-signal-safe calls on static memory.
#include "morepucks/comm/guardian.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <string>

#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include "morepucks/log/logging.hpp"

namespace morepucks::comm {
namespace {

enum MessageKind : std::uint32_t { add_port = 1, release_port = 2, hand_over = 3, host_goodbye = 4 };

/// One message from the program; an add carries the descriptor as SCM_RIGHTS.
struct Message {
  std::uint32_t kind = 0;
  std::uint32_t token = 0;
  std::uint32_t stop_len = 0;
  std::uint32_t confirm_len = 0;
  std::uint8_t stop[Guardian::kMaxStopBytes] = {};
  char confirm[Guardian::kMaxConfirmBytes] = {};
  char name[64] = {};
};

// ---- the child: static memory only, async-signal-safe calls only ------------------------------

constexpr int kMaxPorts = 64;
constexpr int kSocketFd = 3;

struct Slot {
  bool used = false;
  bool retrying = false;
  std::uint32_t token = 0;
  int fd = -1;
  dev_t dev = 0;
  ino_t ino = 0;
  dev_t rdev = 0;
  Message m;
  std::int64_t next_ns = 0;
  std::int64_t until_ns = 0;
  char seen[Guardian::kMaxConfirmBytes * 2] = {};  // the tail of what the robot sent
  std::size_t seen_len = 0;
};

Slot g_slots[kMaxPorts];

std::int64_t nowNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

void say(const char* a, const char* b = "", const char* c = "") {
  const char* parts[] = {"morepucks guardian: ", a, b, c, "\n"};
  for (const char* p : parts) {
    const ssize_t ignored = ::write(2, p, std::strlen(p));
    (void)ignored;
  }
}

void dropSlot(Slot& s) {
  if (s.fd >= 0) ::close(s.fd);
  s = Slot{};
}

void writeStop(Slot& s) {
  const ssize_t n = ::write(s.fd, s.m.stop, s.m.stop_len);
  if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
    say("cannot write the stop to ", s.m.name, "; robot not stopped");
    dropSlot(s);
  }
}

void startRetry(Slot& s, std::int64_t now) {
  if (s.retrying) return;
  s.retrying = true;
  const int flags = fcntl(s.fd, F_GETFL);
  if (flags >= 0) fcntl(s.fd, F_SETFL, flags | O_NONBLOCK);
  if (isatty(s.fd)) tcflush(s.fd, TCIFLUSH);  // an old reply must not confirm the new stop
  s.seen_len = 0;
  // Without a confirmation to read (a Wi-Fi stop packet: TCP delivers it or the connection is
  // gone) the stop is written a few times over one second.
  const std::int64_t give_up_ms = s.m.confirm_len > 0 ? Guardian::kGiveUpMs : 1000;
  s.until_ns = now + give_up_ms * 1000000LL;
  s.next_ns = now + static_cast<std::int64_t>(Guardian::kRetryMs) * 1000000LL;
  writeStop(s);
}

/// Reads what the robot sent; true once the confirmation text was among it.
bool readConfirmation(Slot& s) {
  std::uint8_t buf[256];
  const ssize_t n = ::read(s.fd, buf, sizeof buf);
  if (n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)) {
    dropSlot(s);  // the port is gone: nothing more can reach the robot
    return false;
  }
  for (ssize_t i = 0; i < n; ++i) {
    if (s.seen_len == sizeof s.seen) {
      std::memmove(s.seen, s.seen + 1, sizeof s.seen - 1);
      --s.seen_len;
    }
    s.seen[s.seen_len++] = static_cast<char>(buf[i]);
    const std::size_t c = s.m.confirm_len;
    if (c > 0 && s.seen_len >= c && std::memcmp(s.seen + s.seen_len - c, s.m.confirm, c) == 0) return true;
  }
  return false;
}

void addSlot(const Message& m, int fd) {
  struct stat st {};
  const bool have_stat = fstat(fd, &st) == 0;
  for (Slot& s : g_slots) {  // the same device opened again: its new link stops the robot itself
    if (have_stat && s.used && s.retrying && s.rdev == st.st_rdev && s.dev == st.st_dev && s.ino == st.st_ino) {
      dropSlot(s);
    }
  }
  for (Slot& s : g_slots) {
    if (!s.used) {
      s.used = true;
      s.token = m.token;
      s.fd = fd;
      s.m = m;
      if (have_stat) {
        s.dev = st.st_dev;
        s.ino = st.st_ino;
        s.rdev = st.st_rdev;
      }
      return;
    }
  }
  ::close(fd);
  say("too many ports; not guarding ", m.name);
}

Slot* findSlot(std::uint32_t token) {
  for (Slot& s : g_slots) {
    if (s.used && s.token == token) return &s;
  }
  return nullptr;
}

/// One message from the program; false when the program is gone.
bool receive(bool& goodbye) {
  Message m;
  iovec iov{&m, sizeof m};
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(int))] = {};
  msghdr h{};
  h.msg_iov = &iov;
  h.msg_iovlen = 1;
  h.msg_control = control;
  h.msg_controllen = sizeof control;
  const ssize_t n = recvmsg(kSocketFd, &h, 0);
  if (n < 0 && errno == EINTR) return true;
  if (n <= 0) return false;
  int fd = -1;
  for (cmsghdr* c = CMSG_FIRSTHDR(&h); c != nullptr; c = CMSG_NXTHDR(&h, c)) {
    if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_RIGHTS) std::memcpy(&fd, CMSG_DATA(c), sizeof fd);
  }
  Slot* s = findSlot(m.token);
  switch (m.kind) {
    case add_port:
      if (fd >= 0) addSlot(m, fd);
      return true;
    case release_port:
      if (s != nullptr) dropSlot(*s);
      break;
    case hand_over:
      if (s != nullptr) startRetry(*s, nowNs());
      break;
    case host_goodbye: goodbye = true; break;
    default: break;
  }
  if (fd >= 0) ::close(fd);
  return true;
}

int pendingSlots() {
  int n = 0;
  for (const Slot& s : g_slots) n += s.used ? 1 : 0;
  return n;
}

void hostGone(bool goodbye, std::int64_t now) {
  int stopped = 0;
  for (Slot& s : g_slots) {
    if (!s.used) continue;
    if (goodbye && !s.retrying) {
      dropSlot(s);
    } else if (!s.retrying) {
      startRetry(s, now);
      ++stopped;
    }
  }
  if (stopped > 0) say("the program died; stopping its robots");
}

/// Polls the socket (while the program lives) and every port being stopped; repeats the stops.
[[noreturn]] void guardianLoop() {
  bool host = true;
  for (;;) {
    pollfd fds[kMaxPorts + 1];
    Slot* owners[kMaxPorts + 1] = {};
    nfds_t n = 0;
    if (host) fds[n++] = pollfd{kSocketFd, POLLIN, 0};
    std::int64_t now = nowNs();
    std::int64_t wake = now + 3600LL * 1000000000LL;
    for (Slot& s : g_slots) {
      if (!s.used || !s.retrying) continue;
      owners[n] = &s;
      fds[n++] = pollfd{s.fd, POLLIN, 0};
      wake = std::min(wake, std::min(s.next_ns, s.until_ns));
    }
    if (!host && pendingSlots() == 0) _exit(0);
    const int timeout_ms = static_cast<int>(std::max<std::int64_t>(0, (wake - now) / 1000000LL + 1));
    const int r = poll(fds, n, timeout_ms);
    if (r < 0 && errno != EINTR) _exit(1);
    now = nowNs();
    for (nfds_t i = 0; r > 0 && i < n; ++i) {
      if (fds[i].revents == 0) continue;
      if (owners[i] == nullptr) {
        bool goodbye = false;
        if (!receive(goodbye) || goodbye) {
          host = false;
          ::close(kSocketFd);
          hostGone(goodbye, now);
        }
      } else if (owners[i]->used && readConfirmation(*owners[i])) {
        dropSlot(*owners[i]);
      }
    }
    for (Slot& s : g_slots) {
      if (!s.used || !s.retrying) continue;
      if (now >= s.until_ns) {
        if (s.m.confirm_len > 0) say("no confirmation of the stop from ", s.m.name, " after 30 s; giving up");
        dropSlot(s);
      } else if (now >= s.next_ns) {
        s.next_ns = now + static_cast<std::int64_t>(Guardian::kRetryMs) * 1000000LL;
        writeStop(s);
      }
    }
  }
}

[[noreturn]] void childMain(int sock) {
  setsid();  // its own session: Ctrl-C and a closed terminal reach only the program
  struct sigaction ignore {};
  ignore.sa_handler = SIG_IGN;
  for (int sig : {SIGINT, SIGHUP, SIGTERM, SIGPIPE, SIGQUIT, SIGTSTP}) sigaction(sig, &ignore, nullptr);
  sigset_t none;
  sigemptyset(&none);
  sigprocmask(SIG_SETMASK, &none, nullptr);
  prctl(PR_SET_NAME, "morepucks-guard", 0, 0, 0);
  if (sock != kSocketFd) {
    dup2(sock, kSocketFd);
    ::close(sock);
  }
  if (close_range(kSocketFd + 1, ~0U, 0) != 0) {
    for (int fd = kSocketFd + 1; fd < 4096; ++fd) ::close(fd);
  }
  // Its messages go to a terminal only: holding the program's output pipe open would keep whoever
  // reads it (a shell's $(...), a test harness, CI) waiting for the guardian too.
  const int null = ::open("/dev/null", O_RDWR);
  if (null >= 0) {
    dup2(null, 0);
    dup2(null, 1);
    if (!isatty(2)) dup2(null, 2);
    if (null > kSocketFd) ::close(null);
  }
  guardianLoop();
}

}  // namespace

// ---- the program's side ---------------------------------------------------------------------

Guardian& Guardian::instance() {
  static Guardian g;
  return g;
}

void Guardian::enable() {
  std::lock_guard<std::mutex> lock(mutex_);
  const char* off = std::getenv("MOREPUCKS_NO_GUARDIAN");  // tests of the motor watchdog alone
  if (off != nullptr && std::string(off) == "1") {
    log::logger()->warn("MOREPUCKS_NO_GUARDIAN=1: no guardian process; robots keep their speed if this program dies");
    return;
  }
  enabled_ = true;
}

bool Guardian::enabled() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return enabled_;
}

int Guardian::pid() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return pid_;
}

/// Forks twice (the guardian is nobody's zombie) and learns the guardian's pid over the socket.
bool Guardian::startLocked() {
  int sv[2];
  if (socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0, sv) != 0) return false;
  const pid_t middle = fork();
  if (middle < 0) {
    ::close(sv[0]);
    ::close(sv[1]);
    return false;
  }
  if (middle == 0) {
    const pid_t guardian = fork();
    if (guardian == 0) {
      ::close(sv[0]);
      childMain(sv[1]);
    }
    const std::int32_t id = guardian;
    const ssize_t ignored = ::write(sv[1], &id, sizeof id);
    (void)ignored;
    _exit(guardian > 0 ? 0 : 1);
  }
  ::close(sv[1]);
  int status = 0;
  while (waitpid(middle, &status, 0) < 0 && errno == EINTR) {
  }
  std::int32_t id = 0;
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || ::read(sv[0], &id, sizeof id) != sizeof id) {
    ::close(sv[0]);
    return false;
  }
  socket_ = sv[0];
  pid_ = id;
  log::logger()->debug("guardian process {} started", pid_);
  return true;
}

bool Guardian::sendLocked(std::uint32_t kind, std::uint32_t token, int fd, const std::vector<std::uint8_t>& stop,
                          const std::string& confirmation, const std::string& name) {
  if (socket_ < 0) return false;
  Message m;
  m.kind = kind;
  m.token = token;
  m.stop_len = static_cast<std::uint32_t>(std::min(stop.size(), kMaxStopBytes));
  std::copy_n(stop.begin(), m.stop_len, m.stop);
  m.confirm_len = static_cast<std::uint32_t>(std::min(confirmation.size(), kMaxConfirmBytes));
  std::copy_n(confirmation.begin(), m.confirm_len, m.confirm);
  std::copy_n(name.begin(), std::min(name.size(), sizeof m.name - 1), m.name);
  iovec iov{&m, sizeof m};
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(int))] = {};
  msghdr h{};
  h.msg_iov = &iov;
  h.msg_iovlen = 1;
  if (fd >= 0) {
    h.msg_control = control;
    h.msg_controllen = sizeof control;
    cmsghdr* c = CMSG_FIRSTHDR(&h);
    c->cmsg_level = SOL_SOCKET;
    c->cmsg_type = SCM_RIGHTS;
    c->cmsg_len = CMSG_LEN(sizeof(int));
    std::memcpy(CMSG_DATA(c), &fd, sizeof fd);
  }
  ssize_t n = -1;
  do {
    n = sendmsg(socket_, &h, MSG_NOSIGNAL);
  } while (n < 0 && errno == EINTR);
  return n == static_cast<ssize_t>(sizeof m);
}

std::uint32_t Guardian::guard(int fd, const std::vector<std::uint8_t>& stop, const std::string& confirmation,
                              const std::string& name) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!enabled_ || fd < 0 || failed_) return 0;
  if (socket_ < 0 && !startLocked()) {
    failed_ = true;
    log::logger()->warn("the guardian process could not start ({}); robots keep their speed if this program dies",
                        std::strerror(errno));
    return 0;
  }
  const std::uint32_t token = next_token_++;
  if (!sendLocked(add_port, token, fd, stop, confirmation, name)) {
    log::logger()->warn("the guardian does not answer; {} is not guarded", name);
    return 0;
  }
  return token;
}

void Guardian::release(std::uint32_t token) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (token != 0) sendLocked(release_port, token, -1, {}, {}, {});
}

void Guardian::handOver(std::uint32_t token) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (token != 0) sendLocked(hand_over, token, -1, {}, {}, {});
}

void Guardian::goodbye() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (socket_ < 0) return;
  sendLocked(host_goodbye, 0, -1, {}, {}, {});
  ::close(socket_);
  socket_ = -1;
  pid_ = 0;
}

}  // namespace morepucks::comm
