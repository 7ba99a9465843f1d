// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/comm/codec.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdio>
#include <limits>

#include "morepucks/model/epuck.hpp"

namespace morepucks::comm {
namespace {

bool inInt16(int v) {
  return v >= std::numeric_limits<std::int16_t>::min() && v <= std::numeric_limits<std::int16_t>::max();
}

// Parses comma-separated integers from `s` (no spaces expected; surrounding spaces are tolerated).
// Returns false on anything that is not an integer list.
bool parseIntList(std::string_view s, std::vector<int>& out) {
  out.clear();
  if (s.empty()) return true;
  std::size_t pos = 0;
  while (pos <= s.size()) {
    std::size_t end = s.find(',', pos);
    if (end == std::string_view::npos) end = s.size();
    std::string_view field = s.substr(pos, end - pos);
    while (!field.empty() && field.front() == ' ') field.remove_prefix(1);
    while (!field.empty() && field.back() == ' ') field.remove_suffix(1);
    if (field.empty()) return false;
    int v = 0;
    const char* first = field.data();
    if (*first == '+') ++first;
    auto [ptr, ec] = std::from_chars(first, field.data() + field.size(), v);
    if (ec != std::errc() || ptr != field.data() + field.size()) return false;
    out.push_back(v);
    if (end == s.size()) break;
    pos = end + 1;
  }
  return true;
}

std::int16_t saturateInt16(int v) {
  return static_cast<std::int16_t>(std::clamp(v, -32768, 32767));
}

template <std::size_t N>
bool toArray(const std::vector<int>& v, std::optional<std::array<std::int16_t, N>>& out) {
  if (v.size() != N) return false;
  std::array<std::int16_t, N> a{};
  for (std::size_t i = 0; i < N; ++i) {
    if (!inInt16(v[i])) return false;
    a[i] = static_cast<std::int16_t>(v[i]);
  }
  out = a;
  return true;
}

template <std::size_t N>
std::array<std::int16_t, N> readArray(const std::uint8_t* p) {
  std::array<std::int16_t, N> a{};
  for (std::size_t i = 0; i < N; ++i) a[i] = readInt16(p + 2 * i);
  return a;
}

}  // namespace

// ---- ASCII ------------------------------------------------------------------------------------

std::string ascii::command(char letter, const std::vector<int>& args) {
  const auto c = static_cast<unsigned char>(letter);
  MOREPUCKS_THROW_UNLESS(c >= 0x21 && c <= 0x7E, "ASCII command letter must be printable 7-bit");
  std::string s(1, letter);
  for (int a : args) {
    s += ',';
    s += std::to_string(a);
  }
  s += '\r';
  return s;
}

void LineSplitter::feed(const std::uint8_t* data, std::size_t size, std::vector<std::string>& out) {
  for (std::size_t i = 0; i < size; ++i) {
    const char c = static_cast<char>(data[i]);
    last_cr_ = (c == '\r');
    if (c == '\r' || c == '\n') {
      if (!discarding_ && !partial_.empty()) out.push_back(partial_);
      partial_.clear();
      discarding_ = false;
      continue;
    }
    if (discarding_) continue;
    if (partial_.size() >= max_line_) {
      ++overflows_;
      partial_.clear();
      discarding_ = true;
      continue;
    }
    partial_ += c;
  }
}

std::vector<std::uint8_t> stopFromAnyState() {
  std::vector<std::uint8_t> b(6, 0x00);
  b.push_back('\r');
  const std::string s = ascii::stop();
  b.insert(b.end(), s.begin(), s.end());
  return b;
}

std::vector<std::uint8_t> stopSequence() {
  std::vector<std::uint8_t> b = stopFromAnyState();
  const auto zero = BinaryRequest().setSpeed(0, 0).encode();
  b.insert(b.end(), zero.begin(), zero.end());
  return b;
}

std::vector<std::uint8_t> confirmedStopSequence() {
  std::vector<std::uint8_t> b = stopSequence();
  const std::string e = ascii::getSpeed();
  b.insert(b.end(), e.begin(), e.end());
  return b;
}

AsciiReply parseAsciiLine(std::string_view line, char command, int expected_values) {
  AsciiReply r;
  if (line.empty()) return r;
  r.letter = line.front();
  const char want = static_cast<char>(std::tolower(static_cast<unsigned char>(command)));
  if (line.rfind("z,Command not found", 0) == 0 && want != 'z') {
    r.status = LineStatus::not_found;
    return r;
  }
  if (r.letter != want) {
    r.status = LineStatus::wrong_letter;
    return r;
  }
  std::string_view rest = line.substr(1);
  if (rest.empty()) {
    r.status = (expected_values <= 0) ? LineStatus::ok : LineStatus::malformed;
    return r;
  }
  if (rest.front() != ',') {
    r.status = LineStatus::malformed;
    return r;
  }
  rest.remove_prefix(1);
  r.text = std::string(rest);
  if (want == 'v') {  // free text
    r.status = LineStatus::ok;
    return r;
  }
  std::string_view ints = rest;
  if (want == 'b') {  // "raw (pct%)" on HW 1.3
    const auto paren = ints.find('(');
    if (paren != std::string_view::npos) {
      if (ints.back() != ')') return r;
      ints = ints.substr(0, paren);
      while (!ints.empty() && ints.back() == ' ') ints.remove_suffix(1);
    }
  }
  if (!parseIntList(ints, r.values)) {
    r.values.clear();
    return r;  // malformed
  }
  if (expected_values >= 0 && r.values.size() != static_cast<std::size_t>(expected_values)) return r;
  r.status = LineStatus::ok;
  return r;
}

bool storeAsciiValues(char command, const AsciiReply& reply, SensorValues& values) {
  if (reply.status != LineStatus::ok) return false;
  switch (command) {
    case 'A': return toArray<3>(reply.values, values.accel);
    case 'E':  // the last D as parsed: e-puck2 prints it from a 32-bit int
      if (reply.values.size() != 2) return false;
      values.speed_steps_s =
          std::array<std::int16_t, 2>{saturateInt16(reply.values[0]), saturateInt16(reply.values[1])};
      return true;
    case 'N': return toArray<8>(reply.values, values.proximity);
    case 'O': return toArray<8>(reply.values, values.ambient);
    case 'Q':  // e-puck2 prints 32-bit positions: wrap them like the 16-bit binary counters
      if (reply.values.size() != 2) return false;
      values.steps = std::array<std::int16_t, 2>{wrapStepCounter(reply.values[0]), wrapStepCounter(reply.values[1])};
      return true;
    case 'U': return toArray<3>(reply.values, values.microphone);
    case 'C':
      if (reply.values.size() != 1 || reply.values[0] < 0 || reply.values[0] > 15) return false;
      values.selector = reply.values[0];
      return true;
    case 'b':
      if (reply.values.empty()) return false;
      values.battery_raw = reply.values[0];
      return true;
    default: return false;
  }
}

bool isHardwareVersionLine(std::string_view line) {
  return line.rfind("HW version:", 0) == 0;
}

// ---- binary -----------------------------------------------------------------------------------

void appendInt16(std::vector<std::uint8_t>& out, std::int16_t v) {
  const auto u = static_cast<std::uint16_t>(v);
  out.push_back(static_cast<std::uint8_t>(u & 0xFFU));
  out.push_back(static_cast<std::uint8_t>(u >> 8U));
}

std::int16_t readInt16(const std::uint8_t* p) {
  return static_cast<std::int16_t>(static_cast<std::uint16_t>(p[0] | (static_cast<unsigned>(p[1]) << 8U)));
}

const char* toString(FirmwareVariant v) {
  switch (v) {
    case FirmwareVariant::unknown: return "unknown";
    case FirmwareVariant::btcom: return "BTcom";
    case FirmwareVariant::gctronic: return "GCtronic advanced sercom";
    case FirmwareVariant::webots: return "Webots";
    case FirmwareVariant::epuck2: return "e-puck2 advanced sercom v2";
  }
  return "?";
}

FirmwareVariant detectFirmware(std::string_view t) {
  if (t.rfind("Version", 0) != 0) return FirmwareVariant::unknown;
  if (t.find("(Webots)") != std::string_view::npos) return FirmwareVariant::webots;
  if (t.find("GCtronic") != std::string_view::npos) {
    return t.rfind("Version 2.", 0) == 0 ? FirmwareVariant::epuck2 : FirmwareVariant::gctronic;
  }
  if (t.rfind("Version 2.0.0", 0) == 0) return FirmwareVariant::btcom;
  return FirmwareVariant::unknown;
}

bool supportsGetter(FirmwareVariant v, Getter g) {
  if (g == Getter::battery) return v == FirmwareVariant::gctronic || v == FirmwareVariant::epuck2;
  return true;
}

std::size_t replyBytes(Getter g) {
  switch (g) {
    case Getter::speed: return 4;
    case Getter::proximity:
    case Getter::ambient: return 16;
    case Getter::steps: return 4;
    case Getter::accel:
    case Getter::microphone: return 6;
    case Getter::battery: return 2;
  }
  return 0;
}

std::uint8_t getterByte(Getter g) {
  switch (g) {
    case Getter::speed: return binaryCommandByte('E');
    case Getter::proximity: return binaryCommandByte('N');
    case Getter::ambient: return binaryCommandByte('O');
    case Getter::steps: return binaryCommandByte('Q');
    case Getter::accel: return binaryCommandByte('a');
    case Getter::microphone: return binaryCommandByte('u');
    case Getter::battery: return binaryCommandByte('b');
  }
  return 0;
}

BinaryRequest& BinaryRequest::setSpeed(int left_steps_s, int right_steps_s) {
  MOREPUCKS_THROW_UNLESS(inInt16(left_steps_s) && inInt16(right_steps_s), "binary speed must fit int16");
  body_.push_back(binaryCommandByte('D'));
  appendInt16(body_, static_cast<std::int16_t>(left_steps_s));
  appendInt16(body_, static_cast<std::int16_t>(right_steps_s));
  return *this;
}

BinaryRequest& BinaryRequest::setLed(int led, int state) {
  MOREPUCKS_THROW_UNLESS(led >= 0 && led <= 255 && state >= 0 && state <= 255, "binary LED arguments are bytes");
  body_.push_back(binaryCommandByte('L'));
  body_.push_back(static_cast<std::uint8_t>(led));
  body_.push_back(static_cast<std::uint8_t>(state));
  return *this;
}

BinaryRequest& BinaryRequest::setStepCounters(int left, int right) {
  MOREPUCKS_THROW_UNLESS(inInt16(left) && inInt16(right), "binary step counters must fit int16");
  body_.push_back(binaryCommandByte('P'));
  appendInt16(body_, static_cast<std::int16_t>(left));
  appendInt16(body_, static_cast<std::int16_t>(right));
  return *this;
}

BinaryRequest& BinaryRequest::get(Getter g) {
  body_.push_back(getterByte(g));
  getters_.push_back(g);
  return *this;
}

std::vector<std::uint8_t> BinaryRequest::encode() const {
  std::vector<std::uint8_t> out = body_;
  out.push_back(0x00);
  return out;
}

std::size_t BinaryRequest::replyLength() const {
  std::size_t n = 0;
  for (Getter g : getters_) n += replyBytes(g);
  return n;
}

SensorValues decodeBinaryReply(const BinaryRequest& request, const std::uint8_t* data, std::size_t size) {
  if (size != request.replyLength()) {
    throw ProtocolError("binary reply has " + std::to_string(size) + " bytes, expected " +
                        std::to_string(request.replyLength()));
  }
  SensorValues v;
  const std::uint8_t* p = data;
  for (Getter g : request.getters()) {
    switch (g) {
      case Getter::speed: v.speed_steps_s = readArray<2>(p); break;
      case Getter::proximity: v.proximity = readArray<8>(p); break;
      case Getter::ambient: v.ambient = readArray<8>(p); break;
      case Getter::steps: v.steps = readArray<2>(p); break;
      case Getter::accel: v.accel = readArray<3>(p); break;
      case Getter::microphone: v.microphone = readArray<3>(p); break;
      case Getter::battery: v.battery_raw = static_cast<std::uint16_t>(readInt16(p)); break;
    }
    p += replyBytes(g);
  }
  return v;
}

// ---- streaming extension ----------------------------------------------------------------------

std::string stream::capabilityQuery() {
  return ascii::command('#');
}

std::string stream::subscribe(unsigned mask, int period_ms) {
  return "#,S," + std::to_string(mask) + "," + std::to_string(period_ms) + "\r";
}

std::optional<stream::Capability> stream::parseCapability(std::string_view line) {
  if (line.rfind("#,MP,", 0) != 0) return std::nullopt;
  std::vector<int> v;
  if (!parseIntList(line.substr(5), v) || v.size() != 2 || v[0] < 1 || v[1] < 0) return std::nullopt;
  return Capability{v[0], static_cast<unsigned>(v[1])};
}

std::string stream::armWatchdog(int timeout_ms) {
  return "#,W," + std::to_string(timeout_ms) + "\r";
}

bool stream::isWatchdogConfirmation(std::string_view line, int timeout_ms) {
  if (line.rfind("#,w,", 0) != 0) return false;
  std::vector<int> v;
  return parseIntList(line.substr(4), v) && v.size() == 1 && v[0] == timeout_ms;
}

bool stream::isSubscribeConfirmation(std::string_view line, unsigned mask) {
  if (line.rfind("#,s,", 0) != 0) return false;
  std::vector<int> v;
  return parseIntList(line.substr(4), v) && v.size() == 2 && v[0] >= 0 && static_cast<unsigned>(v[0]) == mask;
}

bool stream::isStreamFrame(std::string_view line) {
  return line.size() >= 2 && line[0] == '!';
}

bool stream::parseStreamFrame(std::string_view line, SensorValues& values) {
  if (!isStreamFrame(line) || line.size() < 3 || line[2] != ',') return false;
  std::vector<int> v;
  if (!parseIntList(line.substr(3), v)) return false;
  switch (line[1]) {
    case 'n': return toArray<8>(v, values.proximity);
    case 'q': return toArray<2>(v, values.steps);
    case 'o': return toArray<8>(v, values.ambient);
    case 'e': return toArray<2>(v, values.speed_steps_s);
    case 'a': return toArray<3>(v, values.accel);
    default: return false;
  }
}

std::string stream::formatStreamFrame(char letter, const std::vector<int>& values) {
  std::string s = "!";
  s += letter;
  for (int x : values) {
    s += ',';
    s += std::to_string(x);
  }
  s += "\r\n";
  return s;
}

// ---- reply reader -----------------------------------------------------------------------------

void ReplyReader::expectBinary(std::size_t n) {
  mode_ = Mode::binary;
  binary_needed_ = n;
  const std::string& partial = lines_.partial();
  skip_lf_ = partial.empty() && lines_.lastWasCr();
  raw_.insert(raw_.end(), partial.begin(), partial.end());
  lines_.reset();
}

void ReplyReader::expectLines() {
  mode_ = Mode::lines;
}
void ReplyReader::expectNothing() {
  mode_ = Mode::idle;
}

void ReplyReader::clear() {
  skip_lf_ = false;
  raw_.clear();
  lines_.reset();
}

void ReplyReader::feed(const std::uint8_t* data, std::size_t size, std::vector<Event>& out) {
  std::size_t i = 0;
  while (i < size || (mode_ == Mode::binary && raw_.size() >= binary_needed_ && binary_needed_ > 0)) {
    if (mode_ == Mode::binary) {
      if (skip_lf_ && i < size) {
        skip_lf_ = false;
        if (data[i] == '\n') {
          ++i;
          continue;
        }
      }
      const std::size_t take = std::min(size - i, binary_needed_ > raw_.size() ? binary_needed_ - raw_.size() : 0);
      raw_.insert(raw_.end(), data + i, data + i + take);
      i += take;
      if (raw_.size() >= binary_needed_) {
        Event e{Event::Kind::binary_reply, {}, {}};
        e.bytes.assign(raw_.begin(), raw_.begin() + static_cast<std::ptrdiff_t>(binary_needed_));
        std::vector<std::uint8_t> rest(raw_.begin() + static_cast<std::ptrdiff_t>(binary_needed_), raw_.end());
        raw_.clear();
        out.push_back(std::move(e));
        mode_ = Mode::idle;
        binary_needed_ = 0;
        if (!rest.empty()) feed(rest.data(), rest.size(), out);  // leftover is line data now
        continue;
      }
      break;  // need more bytes
    }
    std::vector<std::string> lines;
    lines_.feed(data + i, size - i, lines);
    i = size;
    for (auto& l : lines) {
      Event::Kind k = stream::isStreamFrame(l) ? Event::Kind::stream_frame
                      : (mode_ == Mode::lines) ? Event::Kind::line
                                               : Event::Kind::unexpected_line;
      out.push_back(Event{k, {}, std::move(l)});
    }
  }
}

std::string escapeBytes(const std::uint8_t* data, std::size_t size) {
  std::string s;
  for (std::size_t i = 0; i < size; ++i) {
    const unsigned c = data[i];
    if (c >= 0x20 && c < 0x7F && c != '\\') {
      s += static_cast<char>(c);
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02X", c);
      s += buf;
    }
  }
  return s;
}

}  // namespace morepucks::comm
