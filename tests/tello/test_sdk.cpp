// The Tello SDK text layer, pinned with byte strings written from ../shared/reference/tello-sdk.md.
#include <catch2/catch.hpp>

#include <string>

#include "skein/tello/sdk.hpp"

using namespace skein::tello;

namespace {
// The real packet quoted in the reference (SDK 2.0), with its trailing "\r\n".
const std::string kRealState =
    "mid:-1;x:0;y:0;z:0;mpry:0,0,0;pitch:0;roll:5;yaw:0;vgx:0;vgy:0;vgz:0;templ:60;temph:63;"
    "tof:10;h:0;bat:87;baro:17.84;time:0;agx:10.00;agy:-98.00;agz:-988.00;\r\n";
}  // namespace

TEST_CASE("rc is encoded with four clamped integers") {
  CHECK(encode_rc({10, -20, 30, -40}).view() == "rc 10 -20 30 -40");
  CHECK(encode_rc({0, 0, 0, 0}).view() == "rc 0 0 0 0");
  CHECK(encode_rc({250, -101, 100, -100}).view() == "rc 100 -100 100 -100");
  CHECK(encode_rc({-2147483647 - 1, 2147483647, 0, 0}).view() == "rc -100 100 0 0");
}

TEST_CASE("plain commands and argument commands have the SDK's text") {
  CHECK(command_text(Command::command) == "command");
  CHECK(command_text(Command::takeoff) == "takeoff");
  CHECK(command_text(Command::land) == "land");
  CHECK(command_text(Command::emergency) == "emergency");
  CHECK(command_text(Command::stop) == "stop");
  CHECK(command_text(Command::keepalive) == "keepalive");
  CHECK(command_text(Command::battery) == "battery?");
  CHECK(command_text(Command::sdk) == "sdk?");
  CHECK(is_query(Command::battery));
  CHECK(is_query(Command::sn));
  CHECK_FALSE(is_query(Command::land));
  CHECK_FALSE(is_query(Command::command));
  CHECK(encode_speed(50).view() == "speed 50");
  CHECK(encode_speed(5).view() == "speed 10");
  CHECK(encode_speed(1000).view() == "speed 100");
  CHECK(encode_move(Move::forward, 100).view() == "forward 100");
  CHECK(encode_move(Move::up, 1).view() == "up 20");
  CHECK(encode_move(Move::back, 9999).view() == "back 500");
  CHECK(encode_turn(true, 90).view() == "cw 90");
  CHECK(encode_turn(false, 0).view() == "ccw 1");
  CHECK(encode_turn(false, 720).view() == "ccw 360");
}

TEST_CASE("every reply kind is classified and stripped") {
  auto ok = parse_reply("ok\r\n");
  CHECK(ok.kind == ReplyKind::ok);
  CHECK(parse_reply("OK").kind == ReplyKind::ok);
  auto reboot = parse_reply("OK,drone will reboot in 3s");
  CHECK(reboot.kind == ReplyKind::ok);
  CHECK(reboot.text == "drone will reboot in 3s");

  auto err = parse_reply("error Motor stop\r\n");
  CHECK(err.kind == ReplyKind::error);
  CHECK(err.text == "error Motor stop");
  CHECK(parse_reply("error").kind == ReplyKind::error);
  CHECK(parse_reply("error No valid imu").text == "error No valid imu");
  CHECK(parse_reply("error Not joystick").kind == ReplyKind::error);
  auto oor = parse_reply("out of range");
  CHECK(oor.kind == ReplyKind::error);
  CHECK(oor.text == "out of range");

  auto unk = parse_reply("unknown command: sdk?\r\n");
  CHECK(unk.kind == ReplyKind::unknown_command);
  CHECK(unk.text == "sdk?");

  auto bat = parse_reply("87\r\n");
  CHECK(bat.kind == ReplyKind::value);
  CHECK(bat.has_number);
  CHECK(bat.number == 87.0);
  auto sn = parse_reply("0TQZH77ED00H1A");
  CHECK(sn.kind == ReplyKind::value);
  CHECK_FALSE(sn.has_number);
  CHECK(sn.text == "0TQZH77ED00H1A");
  auto neg = parse_reply("-12.5");
  CHECK(neg.has_number);
  CHECK(neg.number == -12.5);
  CHECK_FALSE(parse_reply("12abc").has_number);
  CHECK(parse_reply("okay").kind == ReplyKind::value);  // not "ok"
}

TEST_CASE("garbage replies: lone 0xCC/0xFF, empty, non-printable") {
  CHECK(parse_reply(std::string(1, '\xCC')).kind == ReplyKind::garbage);
  CHECK(parse_reply(std::string(1, '\xFF')).kind == ReplyKind::garbage);
  CHECK(parse_reply("").kind == ReplyKind::garbage);
  CHECK(parse_reply("\r\n").kind == ReplyKind::garbage);
  CHECK(parse_reply(std::string("o\0k", 3)).kind == ReplyKind::garbage);
  CHECK(parse_reply("ok\x01").kind == ReplyKind::garbage);
}

TEST_CASE("the real SDK 2.0 state packet parses by key") {
  StateSample s;
  REQUIRE(parse_state(kRealState, s));
  for (std::size_t i = 0; i < kStateFieldCount; ++i) CHECK(s.has(static_cast<StateField>(i)));
  CHECK(s.unknown_keys == 0);
  CHECK(s.bad_fields == 0);
  CHECK(s.mid == -1);
  CHECK(s.roll == 5);
  CHECK(s.pitch == 0);
  CHECK(s.templ == 60);
  CHECK(s.temph == 63);
  CHECK(s.tof == 10);
  CHECK(s.h == 0);
  CHECK(s.bat == 87);
  CHECK(s.baro == Approx(17.84));
  CHECK(s.agx == Approx(10.0));
  CHECK(s.agy == Approx(-98.0));
  CHECK(s.agz == Approx(-988.0));
}

TEST_CASE("SDK 1.3 state (no mission-pad fields), other order, no trailing CRLF") {
  StateSample s;
  REQUIRE(
      parse_state("bat:42;pitch:-3;roll:2;yaw:-170;vgx:1;vgy:-2;vgz:3;templ:50;temph:52;"
                  "tof:95;h:80;baro:-1.5;time:12;agx:-5.00;agy:3.00;agz:-1001.00",
                  s));
  CHECK_FALSE(s.has(StateField::mid));
  CHECK_FALSE(s.has(StateField::mpry));
  CHECK(s.has(StateField::agz));
  CHECK(s.bat == 42);
  CHECK(s.yaw == -170);
  CHECK(s.vgy == -2);
  CHECK(s.h == 80);
  CHECK(s.tof == 95);
  CHECK(s.time == 12);
  CHECK(s.baro == Approx(-1.5));
  CHECK(s.agz == Approx(-1001.0));
}

TEST_CASE("unknown keys, missing keys and bad values are tolerated and counted") {
  StateSample s;
  REQUIRE(parse_state("foo:1;h:50;newkey:abc;bat:;tof:x12;yaw:7;;mpry:1,2", s));
  CHECK(s.has(StateField::h));
  CHECK(s.h == 50);
  CHECK(s.has(StateField::yaw));
  CHECK(s.yaw == 7);
  CHECK_FALSE(s.has(StateField::bat));    // empty value
  CHECK_FALSE(s.has(StateField::tof));    // not a number
  CHECK_FALSE(s.has(StateField::mpry));   // two of three values
  CHECK_FALSE(s.has(StateField::pitch));  // missing
  CHECK(s.unknown_keys == 2);
  CHECK(s.bad_fields == 3);
  REQUIRE(parse_state("mpry:-4,5,-6;", s));
  CHECK(s.mpry[0] == -4);
  CHECK(s.mpry[1] == 5);
  CHECK(s.mpry[2] == -6);
}

TEST_CASE("truncated and garbage state datagrams") {
  StateSample s;
  // Truncated in the middle of a key: the complete fields before it survive.
  REQUIRE(parse_state(kRealState.substr(0, 60), s));
  CHECK(s.has(StateField::pitch));
  CHECK(s.roll == 5);
  CHECK_FALSE(s.has(StateField::bat));
  CHECK(s.bad_fields == 1);  // the cut token "vgy" has no value

  CHECK_FALSE(parse_state("", s));
  CHECK(s.present == 0);
  CHECK_FALSE(parse_state(std::string(1, '\xCC'), s));
  CHECK_FALSE(parse_state("\xFF\xFE\x01\x02;\x80:1", s));
  CHECK_FALSE(parse_state("hello world", s));
  // A binary token amid good ones is skipped, the rest kept.
  REQUIRE(parse_state(std::string("h:30;\xCC\xCC:1;bat:9;"), s));
  CHECK(s.h == 30);
  CHECK(s.bat == 9);
  CHECK(s.bad_fields == 1);
  // Absurd numbers are rejected rather than overflowing an int.
  REQUIRE(parse_state("h:1e300;bat:5", s));
  CHECK_FALSE(s.has(StateField::h));
  CHECK(s.bat == 5);
}

TEST_CASE("read replies with units parse: the number, the unit tolerated") {
  // Formats reported from real drones (../shared/reference/tello-sdk.md; TelloSwift's
  // DroneTello.swift records "100.0", "15dm", "11s", "85~88C", "875mm", "-102.865509").
  Reply r = parse_reply("100.0\r\n");  // speed?
  CHECK(r.kind == ReplyKind::value);
  CHECK(r.has_number);
  CHECK(r.number == Approx(100.0));
  CHECK(r.unit.empty());
  r = parse_reply("11s\r\n");  // time?
  CHECK(r.has_number);
  CHECK(r.number == Approx(11.0));
  CHECK(r.unit == "s");
  double cm = 0;
  r = parse_reply("100mm");  // tof?
  CHECK(r.has_number);
  CHECK(r.unit == "mm");
  REQUIRE(length_cm(r, cm));
  CHECK(cm == Approx(10.0));
  r = parse_reply("10dm\r\n");  // height?
  REQUIRE(length_cm(r, cm));
  CHECK(cm == Approx(100.0));
  CHECK(r.number == Approx(10.0));
  r = parse_reply("-102.865509");  // baro?
  CHECK(r.has_number);
  CHECK(r.number == Approx(-102.865509));
  CHECK_FALSE(length_cm(parse_reply("11s"), cm));  // a time is no length
  int lo = 0, hi = 0;
  r = parse_reply("63~65C\r\n");  // temp?: a range, no single number
  CHECK(r.kind == ReplyKind::value);
  CHECK_FALSE(r.has_number);
  REQUIRE(parse_temperature(r.text, lo, hi));
  CHECK(lo == 63);
  CHECK(hi == 65);
  REQUIRE(parse_temperature("70C", lo, hi));
  CHECK((lo == 70 && hi == 70));
  CHECK_FALSE(parse_temperature("65~63C", lo, hi));
  CHECK_FALSE(parse_temperature("63~65", lo, hi));
  CHECK_FALSE(parse_temperature("~C", lo, hi));
  // A serial number or unknown suffix is no number.
  CHECK_FALSE(parse_reply("0TQZH77ED00H1A").has_number);
  CHECK_FALSE(parse_reply("12kg").has_number);
  CHECK_FALSE(parse_reply("mm").has_number);
}

TEST_CASE("attitude and acceleration replies read as state key:value pairs") {
  StateSample s;
  REQUIRE(parse_state("pitch:0;roll:-1;yaw:12;\r\n", s));
  CHECK(s.has(StateField::pitch));
  CHECK(s.roll == -1);
  CHECK(s.yaw == 12);
  CHECK_FALSE(s.has(StateField::agx));
  REQUIRE(parse_state("agx:-5.00;agy:7.00;agz:-999.00;", s));
  CHECK(s.agx == Approx(-5.0));
  CHECK(s.agy == Approx(7.0));
  CHECK(s.agz == Approx(-999.0));
  CHECK(parse_reply("pitch:0;roll:0;yaw:0;").kind == ReplyKind::value);
}

TEST_CASE("error replies are classified by what they say") {
  struct Case {
    const char* text;
    ErrorKind kind;
  };
  const Case cases[] = {{"error", ErrorKind::bare},
                        {"error Motor stop\r\n", ErrorKind::motor_stop},
                        {"error Not joystick", ErrorKind::not_joystick},
                        {"error No valid imu", ErrorKind::no_valid_imu},
                        {"error Auto land", ErrorKind::auto_land},
                        {"error Auto Land", ErrorKind::auto_land},
                        {"error Run timeout", ErrorKind::run_timeout},
                        {"out of range", ErrorKind::out_of_range},
                        {"error Something new", ErrorKind::other},
                        {"unknown command: motoron", ErrorKind::unknown_command}};
  for (const Case& c : cases) {
    INFO(c.text);
    const Reply r = parse_reply(c.text);
    CHECK(r.error == c.kind);
    CHECK(error_kind_name(r.error) != "none");
  }
  CHECK(parse_reply("ok").error == ErrorKind::none);
  CHECK(parse_reply("87").error == ErrorKind::none);
  CHECK(parse_reply("\xCC").error == ErrorKind::none);
  CHECK(error_kind_name(ErrorKind::motor_stop) == "motor_stop");
}
