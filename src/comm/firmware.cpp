// SPDX-License-Identifier: GPL-3.0-or-later
// The GCtronic firmware's byte interpreter (see firmware.hpp); replies in its shapes, wording of
// the help text the emulator's own.
#include "morepucks/comm/firmware.hpp"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <cstring>

#include "morepucks/comm/codec.hpp"

namespace morepucks::comm {
namespace {
using std::chrono::milliseconds;
constexpr const char* kVersion = "Version 1.2.2 August 2008 GCtronic";
constexpr const char* kHwVersion = "HW version: 1300";
constexpr const char* kVersion2 = "Version 2.0 January 2018 GCtronic";  // e-puck 2, Asercom2.c (§10.3.2)
constexpr const char* kHwVersion2 = "HW version: FFF7";                 // a fixed 0xFFF7: no EEPROM
constexpr int kBattery2Raw = 3441;                                      // 4.20 V: "b,3441 (100%)"
constexpr int kTofMm = 120;
constexpr const char* kNotFound = "z,Command not found\r\n";
constexpr std::size_t kMaxLine = 4096;         // the firmware's line buffer is several KB
constexpr milliseconds kCalibrationBusy{150};  // K: sampling between its two lines
constexpr milliseconds kRebootBusy{20};        // R: reboot before the selector line
constexpr std::uint8_t kStaleLineByte = '~';   // leaveParserIn(mid_line): not a command letter

std::vector<int> parseArgs(const std::string& line) {
  // "X,1,-2,3": integers after the commas; unparsable fields count as 0 (sscanf-like).
  std::vector<int> out;
  std::size_t pos = line.find(',');
  while (pos != std::string::npos) {
    const std::size_t next = line.find(',', pos + 1);
    const std::string f = line.substr(pos + 1, next == std::string::npos ? std::string::npos : next - pos - 1);
    out.push_back(static_cast<int>(std::strtol(f.c_str(), nullptr, 10)));
    pos = next;
  }
  return out;
}

// Help text in the shape of the firmware's (a bare LF first, no 'h' echo, one line per command).
std::string helpText() {
  static const char* const kLines[] = {"\"A\"               Accelerometer",
                                       "\"B,#\"             Body led 0=off 1=on 2=inverse",
                                       "\"b\"               Battery state",
                                       "\"C\"               Selector position",
                                       "\"D,#,#\"           Set motor speed left,right",
                                       "\"E\"               Get motor speed left,right",
                                       "\"F,#\"             Front led 0=off 1=on 2=inverse",
                                       "\"H\"               Help",
                                       "\"L,#,#\"           Led number,0=off 1=on 2=inverse",
                                       "\"N\"               Proximity",
                                       "\"O\"               Light sensors",
                                       "\"P,#,#\"           Set motor position left,right",
                                       "\"Q\"               Get motor position left,right",
                                       "\"R\"               Reset e-puck",
                                       "\"S\"               Stop e-puck and turn off leds",
                                       "\"T,#\"             Play sound 1-5 else stop",
                                       "\"U\"               Microphone amplitudes",
                                       "\"V\"               Version of the firmware",
                                       "\"#\"               MORE-pucks streaming extension (emulator only)"};
  std::string s = "\n";
  for (const char* l : kLines) s += std::string(l) + "\r\n";
  return s;
}

std::string joinInts(char letter, const std::vector<int>& v) {
  std::string s(1, letter);
  for (int x : v) s += "," + std::to_string(x);
  return s + "\r\n";
}

std::size_t binaryArgBytes(std::uint8_t c, FirmwareModel model) {
  if (c == binaryCommandByte('D') || c == binaryCommandByte('P')) return 4;
  if (c == binaryCommandByte('L')) return 2;
  if (c == binaryCommandByte('W')) return 3;
  if (model == FirmwareModel::epuck2) {  // Asercom2.c's own commands (docs/protocol.md §10.3.3)
    switch (c) {
      case 0xF7: return 19;  // -0x09 set all actuators
      case 0xF6: return 12;  // -0x0A the four RGB LEDs
      case 0xF1:             // -0x0F magnetometer, -0x10 proximity sampling, -0x11 ToF
      case 0xF0:
      case 0xEF: return 1;
      case 0xA7: return 2;   // -'Y' I2C read
      case 0x89: return 35;  // -'w' RGB panel
      default: break;
    }
  }
  return 0;
}

void appendFloat(std::vector<std::uint8_t>& out, float f) {
  std::uint32_t u = 0;
  std::memcpy(&u, &f, sizeof u);
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>(u >> (8 * i)));  // IEEE-754, LE
}

void appendInts(std::vector<std::uint8_t>& out, const std::vector<int>& v) {
  for (int x : v) appendInt16(out, static_cast<std::int16_t>(x));
}

char streamLetter(unsigned bit) {
  switch (bit) {
    case stream::proximity: return 'n';
    case stream::steps: return 'q';
    case stream::ambient: return 'o';
    case stream::speed: return 'e';
    default: return 'a';
  }
}
}  // namespace

const char* toString(FirmwareModel m) {
  return m == FirmwareModel::epuck2 ? "epuck2" : "gctronic";
}

std::optional<FirmwareModel> firmwareModelNamed(std::string_view name) {
  if (name == "gctronic") return FirmwareModel::epuck1;
  if (name == "epuck2") return FirmwareModel::epuck2;
  return std::nullopt;
}

int maxSpeedSteps(FirmwareModel m) {
  return m == FirmwareModel::epuck2 ? 1100 : 1000;
}

const char* toString(ParserState s) {
  switch (s) {
    case ParserState::idle: return "idle";
    case ParserState::after_cr: return "after_cr";
    case ParserState::mid_line: return "mid_line";
    case ParserState::binary: return "binary";
    case ParserState::binary_args: return "binary_args";
  }
  return "?";
}

EpuckFirmware::EpuckFirmware(EpuckBody& body, bool streaming_extension, FirmwareModel model)
    : body_(body), streaming_extension_(streaming_extension), model_(model) {}

// ---- the main loop's byte dispatch -----------------------------------------------------------
void EpuckFirmware::feed(std::uint8_t b, FirmwareOutput& out) {
  const bool eol = b == '\r' || b == '\n';
  switch (state_) {
    case ParserState::idle:
      if (b == 0) return;  // ignored at top level
      if (b & 0x80U) {
        state_ = ParserState::binary;
        bin_reply_.clear();
        beginBinaryCommand(b, out);
      } else if (eol) {
        state_ = ParserState::after_cr;  // text mode: CR/LF skipped, then any byte starts the line
      } else {
        startLine(b);
      }
      return;
    case ParserState::after_cr:
      if (!eol) startLine(b);  // whatever its value: 0x00 and binary command bytes included
      return;
    case ParserState::mid_line:
      if (eol) {
        state_ = ParserState::idle;
        executeText(line_, out);
        line_.clear();
      } else if (line_.size() < kMaxLine) {
        line_ += static_cast<char>(b);
      }
      return;
    case ParserState::binary:
      if (b == 0) {
        state_ = ParserState::idle;
        if (!bin_reply_.empty()) out.replies.push_back({milliseconds(0), bin_reply_});
        bin_reply_.clear();
      } else if (b & 0x80U) {
        beginBinaryCommand(b, out);
      }  // positive bytes inside a binary sequence are ignored
      return;
    case ParserState::binary_args:
      bin_args_.push_back(b);
      if (bin_args_.size() >= bin_need_) {
        state_ = ParserState::binary;
        executeBinary(bin_cmd_, out);
      }
      return;
  }
}

void EpuckFirmware::startLine(std::uint8_t first) {
  line_.assign(1, static_cast<char>(first));
  state_ = ParserState::mid_line;
}

void EpuckFirmware::leaveParserIn(ParserState s) {
  line_.clear();
  bin_args_.clear();
  bin_reply_.clear();
  state_ = s;
  if (s == ParserState::mid_line) line_.assign(1, static_cast<char>(kStaleLineByte));
  if (s == ParserState::binary_args) {
    bin_cmd_ = binaryCommandByte('D');
    bin_need_ = 4;
    bin_args_.push_back(0x10);
  }
}

void EpuckFirmware::reply(FirmwareOutput& out, const std::string& s, milliseconds pause) {
  out.replies.push_back({pause, std::vector<std::uint8_t>(s.begin(), s.end())});
}

void EpuckFirmware::setSpeed(int left, int right, FirmwareOutput& out) {
  body_.setSpeedCommand(left, right);
  ++speed_commands_;
  out.speeds_set.emplace_back(body_.leftCommand(), body_.rightCommand());
}

void EpuckFirmware::remoteControl(int left_steps_s, int right_steps_s, FirmwareOutput& out) {
  if (model_ == FirmwareModel::epuck2) return;  // its remote moves nothing over Bluetooth (§10.3.1)
  echo_left_ = left_steps_s;                    // the remote handler writes the same speed variables as D
  echo_right_ = right_steps_s;
  body_.setSpeedCommand(left_steps_s, right_steps_s);
  out.speeds_set.emplace_back(body_.leftCommand(), body_.rightCommand());
}

void EpuckFirmware::driveAsPreviousHost(int left_steps_s, int right_steps_s, FirmwareOutput& out) {
  echo_left_ = left_steps_s;
  echo_right_ = right_steps_s;
  echo_binary_ = false;
  setSpeed(left_steps_s, right_steps_s, out);
}

void EpuckFirmware::reboot(FirmwareOutput& out) {  // e-puck 1 only: the e-puck 2's R does nothing
  body_.setSpeedCommand(0, 0);
  body_.setStepCounters(0, 0);
  out.speeds_set.emplace_back(0, 0);
  echo_left_ = echo_right_ = 0;
  sub_mask_ = 0;
  watchdog_ms_ = 0;
  leaveParserIn(ParserState::idle);
  reply(out, "Selector pos 3\r\n", kRebootBusy);  // the e-puck 1 demo prints its selector first
  reply(out, "\f\aWELCOME to the SerCom protocol on e-Puck\r\nthe EPFL education robot type \"H\" for help\r\n");
}

// ---- text commands --------------------------------------------------------------------------
void EpuckFirmware::executeText(const std::string& l, FirmwareOutput& out) {
  ++commands_;
  char c = l[0];
  if (c != 'b' && c != 'g') c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  const std::vector<int> a = parseArgs(l);
  if (model_ == FirmwareModel::epuck2 && executeTextEpuck2(c, a, out)) return;
  auto arg = [&](std::size_t i, int previous) { return i < a.size() ? a[i] : previous; };
  switch (c) {
    case 'B': reply(out, "b\r\n"); break;
    case 'D':
      echo_left_ = arg(0, echo_left_);  // as parsed, before the motor library clamps it
      echo_right_ = arg(1, echo_right_);
      echo_binary_ = false;
      setSpeed(echo_left_, echo_right_, out);
      reply(out, "d\r\n");
      break;
    case 'F': reply(out, "f\r\n"); break;
    case 'H': reply(out, helpText()); break;
    case 'K':
      reply(out, "k, Starting calibration - Remove any object in sensors range\r\n");
      reply(out, "k, Calibration finished\r\n", kCalibrationBusy);
      break;
    case 'L': reply(out, "l\r\n"); break;
    case 'P':  // sets the step counters; a missing argument keeps its counter
      body_.setStepCounters(static_cast<std::int16_t>(arg(0, body_.leftSteps())),
                            static_cast<std::int16_t>(arg(1, body_.rightSteps())));
      reply(out, "p\r\n");
      break;
    case 'R':
      reply(out, "r\r\n");
      reboot(out);
      break;
    case 'S':  // zeroes the motors only: E still echoes the last D
      setSpeed(0, 0, out);
      reply(out, "s\r\n");
      break;
    case 'T': reply(out, "t\r\n"); break;
    case 'V': reply(out, std::string("v,") + kVersion + "\r\n" + kHwVersion + "\r\n"); break;
    case '#': executeStreaming(l, out); break;
    default: executeTextSensor(c, out); break;
  }
}

/// The text commands whose replies differ on the e-puck 2 (docs/protocol.md §10.3.2); false for
/// the others, which answer as on the e-puck 1.
bool EpuckFirmware::executeTextEpuck2(char c, const std::vector<int>& a, FirmwareOutput& out) {
  switch (c) {
    case 'V': reply(out, std::string("v,") + kVersion2 + "\r\n" + kHwVersion2 + "\r\n"); return true;
    case 'R': return true;  // no reply and no reset: the code for both is commented out
    case 'b': reply(out, "b," + std::to_string(kBattery2Raw) + " (100%)\r\n"); return true;
    case 'Q':  // the 32-bit counters, not wrapped at 16 bits
      reply(out,
            "q," + std::to_string(body_.leftStepsTotal()) + "," + std::to_string(body_.rightStepsTotal()) + "\r\n");
      return true;
    case 'P':
      body_.setStepTotals(a.size() > 0 ? a[0] : body_.leftStepsTotal(), a.size() > 1 ? a[1] : body_.rightStepsTotal());
      reply(out, "p\r\n");
      return true;
    case 'E': reply(out, echoText()); return true;
    case 'I':
      reply(out, "i," + std::to_string(cam_mode_) + "," + std::to_string(cam_width_) + "," +
                     std::to_string(cam_height_) + "," + std::to_string(cam_zoom_) + "," +
                     std::to_string(cam_width_ * cam_height_ * (cam_mode_ == 0 ? 1 : 2)) + "\r\n");
      return true;
    case 'J': {
      const int mode = a.size() > 0 ? a[0] : cam_mode_;
      const int w = a.size() > 1 ? a[1] : cam_width_;
      const int h = a.size() > 2 ? a[2] : cam_height_;
      const bool fits = w > 0 && h > 0 && w * h * (mode == 0 ? 1 : 2) <= 4136;
      cam_mode_ = fits ? (mode == 0 ? 0 : 1) : 1;  // too large: 40 x 40 RGB565
      cam_width_ = fits ? w : 40;
      cam_height_ = fits ? h : 40;
      const int z = a.size() > 3 ? a[3] : cam_zoom_;
      cam_zoom_ = (z == 1 || z == 2 || z == 4) ? z : 4;
      reply(out, "j\r\n");
      return true;
    }
    case 'M': reply(out, joinInts('m', {500, 500, 500, 500, 500})); return true;
    default: return false;
  }
}

/// E: the last speed as parsed; after a binary D the e-puck 2 prints it as an unsigned 16-bit
/// number (plain char is unsigned on its ARM build: -300 prints 65236).
std::string EpuckFirmware::echoText() const {
  if (!echo_binary_) return joinInts('e', {echo_left_, echo_right_});
  auto u16 = [](int v) { return static_cast<int>(static_cast<std::uint16_t>(static_cast<std::int16_t>(v))); };
  return joinInts('e', {u16(echo_left_), u16(echo_right_)});
}

void EpuckFirmware::executeTextSensor(char c, FirmwareOutput& out) {
  switch (c) {
    case 'A': reply(out, joinInts('a', {2048, 2048, 2848})); break;
    case 'b': reply(out, "b,3650 (87%)\r\n"); break;
    case 'C': reply(out, "c,3\r\n"); break;
    case 'E': reply(out, joinInts('e', {echo_left_, echo_right_})); break;
    case 'N': reply(out, joinInts('n', {proximity_.begin(), proximity_.end()})); break;
    case 'O': reply(out, joinInts('o', {ambient_.begin(), ambient_.end()})); break;
    case 'Q': reply(out, joinInts('q', {body_.leftSteps(), body_.rightSteps()})); break;
    case 'U': reply(out, "u,12,15,9\r\n"); break;
    default: reply(out, kNotFound); break;
  }
}

void EpuckFirmware::executeStreaming(const std::string& l, FirmwareOutput& out) {
  if (!streaming_extension_) {
    reply(out, kNotFound);
    return;
  }
  const std::vector<int> a = parseArgs(l);
  if (l.rfind("#,W,", 0) == 0) {
    watchdog_ms_ = std::max(0, a.size() > 1 ? a[1] : 0);  // a[0] is the W
    watchdog_since_ = {};                                 // the timer starts at the next check
    watchdog_tripped_ = false;
    reply(out, "#,w," + std::to_string(watchdog_ms_) + "\r\n");
  } else if (l.rfind("#,S,", 0) == 0) {
    sub_mask_ = static_cast<unsigned>(a.size() > 1 ? a[1] : 0) & stream::kAllSensors;
    sub_period_ms_ = std::max(0, a.size() > 2 ? a[2] : 20);
    for (auto& s : last_sent_) s = Sent{};
    reply(out, "#,s," + std::to_string(sub_mask_) + "," + std::to_string(sub_period_ms_) + "\r\n");
  } else {
    reply(out, "#,MP," + std::to_string(stream::kWatchdogVersion) + "," + std::to_string(stream::kAllSensors) + "\r\n");
  }
}

// ---- binary commands ------------------------------------------------------------------------
void EpuckFirmware::beginBinaryCommand(std::uint8_t c, FirmwareOutput& out) {
  bin_cmd_ = c;
  bin_need_ = binaryArgBytes(c, model_);
  bin_args_.clear();
  if (bin_need_ > 0) {
    state_ = ParserState::binary_args;
  } else {
    executeBinary(c, out);
  }
}

void EpuckFirmware::executeBinary(std::uint8_t c, FirmwareOutput& out) {
  ++commands_;
  if (model_ == FirmwareModel::epuck2 && executeBinaryEpuck2(c)) {
    if (c == 0xF7) out.speeds_set.emplace_back(body_.leftCommand(), body_.rightCommand());
    return;
  }
  if (c == binaryCommandByte('D')) {
    echo_left_ = readInt16(bin_args_.data());
    echo_right_ = readInt16(bin_args_.data() + 2);
    echo_binary_ = true;
    setSpeed(echo_left_, echo_right_, out);
  } else if (c == binaryCommandByte('P')) {
    body_.setStepCounters(readInt16(bin_args_.data()), readInt16(bin_args_.data() + 2));
  } else if (c == binaryCommandByte('L') || c == binaryCommandByte('W')) {
    // LEDs / I2C: no visible effect in the emulator
  } else if (c == binaryCommandByte('a')) {
    appendInts(bin_reply_, {2048, 2048, 2848});
  } else if (c == binaryCommandByte('A')) {
    // The filtered accelerometer: magnitude, orientation, inclination as three floats. Flat and
    // still (x = y = 0, z = 800 after the 2048 offset): 800, and 0 for both angles.
    appendFloat(bin_reply_, 800.0F);
    appendFloat(bin_reply_, 0.0F);
    appendFloat(bin_reply_, 0.0F);
  } else if (c == binaryCommandByte('b')) {
    appendInts(bin_reply_, {3650});
  } else if (c == binaryCommandByte('E')) {
    appendInts(bin_reply_, {echo_left_, echo_right_});
  } else if (c == binaryCommandByte('M')) {
    // floor and cliff sensors compiled in: 5 values on the e-puck 1, 4 on the e-puck 2
    bin_reply_.insert(bin_reply_.end(), model_ == FirmwareModel::epuck2 ? 8 : 10, 0);
  } else if (c == binaryCommandByte('N')) {
    appendInts(bin_reply_, {proximity_.begin(), proximity_.end()});
  } else if (c == binaryCommandByte('O')) {
    appendInts(bin_reply_, {ambient_.begin(), ambient_.end()});
  } else if (c == binaryCommandByte('Q')) {
    appendInts(bin_reply_, {body_.leftSteps(), body_.rightSteps()});
  } else if (c == binaryCommandByte('u')) {
    appendInts(bin_reply_, {12, 15, 9});
  } else {
    --commands_;  // unknown binary commands are silently ignored
  }
}

/// The e-puck 2's binary commands (docs/protocol.md §10.3.3); false for the shared ones.
bool EpuckFirmware::executeBinaryEpuck2(std::uint8_t c) {
  switch (c) {
    case 0xF8: {  // -0x08 all sensors, 103 bytes
      const auto b = allSensors();
      bin_reply_.insert(bin_reply_.end(), b.begin(), b.end());
      return true;
    }
    case 0xF7: setAllActuators(); return true;
    case 0xF6: return true;                                             // RGB LEDs
    case 0xF5: bin_reply_.push_back(0); return true;                    // button
    case 0xF4: bin_reply_.insert(bin_reply_.end(), 8, 0); return true;  // 4 microphones
    case 0xF3: appendInts(bin_reply_, {kTofMm}); return true;           // ToF distance
    case 0xF2: bin_reply_.push_back(1); return true;                    // micro-SD present
    case 0xF1:
    case 0xF0:
    case 0xEF: bin_reply_.push_back(0); return true;                    // magnetometer, proximity, ToF on/off
    case 0x99: bin_reply_.insert(bin_reply_.end(), 6, 0); return true;  // -'g' gyro
    case 0x8C: bin_reply_.push_back(0); return true;                    // -'t': always 0
    case 0xAB: return true;                                             // -'U': nothing
    case 0xA7: bin_reply_.push_back(0); return true;                    // -'Y' I2C read
    case 0x89: return true;                                             // -'w' RGB panel
    case 0x9E: appendInts(bin_reply_, {kBattery2Raw}); return true;
    case 0xB7: {  // -'I': mode, width, height, then the pixels (a synthetic gradient)
      bin_reply_.push_back(static_cast<std::uint8_t>(cam_mode_));
      bin_reply_.push_back(static_cast<std::uint8_t>(cam_width_));
      bin_reply_.push_back(static_cast<std::uint8_t>(cam_height_));
      const int n = cam_width_ * cam_height_ * (cam_mode_ == 0 ? 1 : 2);
      for (int i = 0; i < n; ++i) bin_reply_.push_back(static_cast<std::uint8_t>(i * 7));
      return true;
    }
    default: return false;
  }
}

/// -0x08's 103 bytes: the layout of docs/protocol.md §10.2.4 (offsets 0-101), byte 102 spare.
std::vector<std::uint8_t> EpuckFirmware::allSensors() const {
  std::vector<std::uint8_t> b;
  appendInts(b, {0, 0, 800});                        // accelerometer, offset removed
  appendFloat(b, 800.0F);                            // magnitude
  appendFloat(b, 0.0F);                              // orientation
  appendFloat(b, 0.0F);                              // inclination
  appendInts(b, {0, 0, 0});                          // gyro
  for (int i = 0; i < 3; ++i) appendFloat(b, 0.0F);  // magnetometer
  b.push_back(25);                                   // temperature, degrees C
  appendInts(b, {proximity_.begin(), proximity_.end()});
  appendInts(b, {ambient_.begin(), ambient_.end()});
  appendInts(b, {kTofMm});
  appendInts(b, {12, 15, 9, 11});  // microphones
  appendInts(b, {body_.leftSteps(), body_.rightSteps()});
  appendInts(b, {kBattery2Raw});
  b.push_back(1);                                 // micro-SD
  b.insert(b.end(), {0, 0, 0});                   // TV remote: check, address, data
  b.push_back(3);                                 // selector
  appendInts(b, {500, 500, 500, 900, 900, 900});  // ground proximity, ground ambient
  b.push_back(0);                                 // spare
  return b;
}

/// -0x09: settings, speeds (or step counters), LEDs, sound (docs/protocol.md §10.2.2, bytes 2-20).
void EpuckFirmware::setAllActuators() {
  const std::uint8_t settings = bin_args_[0];
  const int left = readInt16(bin_args_.data() + 1);
  const int right = readInt16(bin_args_.data() + 3);
  if (settings & 0x04U) {  // the two bytes as counters, not sign-extended
    body_.setStepTotals(static_cast<std::uint16_t>(left), static_cast<std::uint16_t>(right));
    return;
  }
  echo_left_ = left;
  echo_right_ = right;
  echo_binary_ = true;
  body_.setSpeedCommand(left, right);
  ++speed_commands_;
}

// ---- streaming extension --------------------------------------------------------------------
bool EpuckFirmware::checkWatchdog(std::chrono::steady_clock::time_point now, FirmwareOutput& out) {
  if (watchdog_ms_ <= 0) return false;
  if (watchdog_since_ == std::chrono::steady_clock::time_point{} || commands_ != watchdog_seen_commands_) {
    watchdog_seen_commands_ = commands_;  // a command arrived: the silence starts again
    watchdog_since_ = now;
    watchdog_tripped_ = false;
    return false;
  }
  if (watchdog_tripped_ || now - watchdog_since_ < milliseconds(watchdog_ms_)) return false;
  watchdog_tripped_ = true;
  if (body_.leftCommand() == 0 && body_.rightCommand() == 0) return false;
  body_.setSpeedCommand(0, 0);  // like S: E still echoes the last D
  out.speeds_set.emplace_back(0, 0);
  ++watchdog_stops_;
  return true;
}

void EpuckFirmware::streamUpdates(std::chrono::steady_clock::time_point now, FirmwareOutput& out) {
  if (sub_mask_ == 0 || state_ != ParserState::idle) return;
  for (unsigned i = 0; i < last_sent_.size(); ++i) {
    const unsigned bit = 1U << i;
    if (!(sub_mask_ & bit)) continue;
    Sent& s = last_sent_[i];
    if (now - s.t < milliseconds(sub_period_ms_)) continue;
    std::vector<int> v;
    switch (bit) {
      case stream::proximity: v.assign(proximity_.begin(), proximity_.end()); break;
      case stream::steps: v = {body_.leftSteps(), body_.rightSteps()}; break;
      case stream::ambient: v.assign(ambient_.begin(), ambient_.end()); break;
      case stream::speed: v = {body_.leftCommand(), body_.rightCommand()}; break;
      default: v = {2048, 2048, 2848}; break;
    }
    if (v == s.v && s.t != std::chrono::steady_clock::time_point{}) continue;
    reply(out, stream::formatStreamFrame(streamLetter(bit), v));
    s.v = std::move(v);
    s.t = now;
  }
}

}  // namespace morepucks::comm
