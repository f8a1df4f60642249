// The robot link's RSI codec (online/live/rsi_protocol.h): round trips, the public clients' datagrams,
// every parse status, and no allocation on the real-time path.
#include "online/live/rsi_protocol.h"

#include <gtest/gtest.h>
#include <pugixml.hpp>

#include <cmath>
#include <cstring>
#include <random>
#include <string>

#include "core/config.h"
#include "tests/common/allocation_counter.h"

namespace cms::live {
namespace {

// Six decimals are printed: a value comes back within half a unit of the sixth decimal.
constexpr double kPrintedResolution = 0.5e-6 + 1e-12;

RsiParseStatus ParseRobotText(RsiParser& parser, const std::string& text, RobotDatagram* out) {
  return parser.ParseRobot(text.data(), text.size(), out);
}
RsiParseStatus ParseCorrectionText(RsiParser& parser, const std::string& text, CorrectionDatagram* out) {
  return parser.ParseCorrection(text.data(), text.size(), out);
}

const std::string kRobot =
    "<Rob TYPE=\"KUKA\"><AIPos A1=\"1.5\" A2=\"-2.25\" A3=\"3\" A4=\"4e1\" A5=\"-0.5\" A6=\"6.000001\"/>"
    "<EIPos E1=\"5000.0\" E2=\"1550\"/><Delay D=\"3\"/><IPOC>123456</IPOC></Rob>";

TEST(RsiProtocolTest, RoundTripCorrectionAndRobot) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> value(-2000.0, 2000.0);
  RsiParser parser;
  char buffer[kMaxDatagramSize + 1];
  for (int trial = 0; trial < 200; ++trial) {
    CorrectionDatagram correction;
    for (int i = 0; i < kNumAxes; ++i) correction.correction[i] = value(rng);
    correction.ipoc = rng() * 4096ull + trial;
    const int n = FormatCorrection(correction, buffer, sizeof(buffer));
    ASSERT_GT(n, 0);
    EXPECT_EQ(std::strlen(buffer), static_cast<std::size_t>(n));
    CorrectionDatagram back;
    ASSERT_EQ(parser.ParseCorrection(buffer, n, &back), RsiParseStatus::kOk) << buffer;
    EXPECT_EQ(back.ipoc, correction.ipoc);
    for (int i = 0; i < kNumAxes; ++i) EXPECT_NEAR(back.correction[i], correction.correction[i], kPrintedResolution);

    RobotDatagram robot;
    for (int i = 0; i < kNumAxes; ++i) robot.robot_values[i] = value(rng);
    for (int i = 0; i < kNumAxes; ++i) robot.setpoint_values[i] = value(rng);
    robot.has_setpoint = trial % 2 == 0;
    robot.has_delay = trial % 3 != 0;
    robot.delay = robot.has_delay ? trial : 0;
    robot.ipoc = ~0ull - trial;
    const int m = FormatRobot(robot, buffer, sizeof(buffer));
    ASSERT_GT(m, 0);
    RobotDatagram robot_back;
    ASSERT_EQ(parser.ParseRobot(buffer, m, &robot_back), RsiParseStatus::kOk) << buffer;
    EXPECT_EQ(robot_back.ipoc, robot.ipoc);
    EXPECT_EQ(robot_back.has_delay, robot.has_delay);
    EXPECT_EQ(robot_back.delay, robot.delay);
    EXPECT_TRUE(robot_back.has_setpoint);  // ASPos/ESPos are always written
    const VecAxes& setpoint = robot.has_setpoint ? robot.setpoint_values : robot.robot_values;
    for (int i = 0; i < kNumAxes; ++i) {
      EXPECT_NEAR(robot_back.robot_values[i], robot.robot_values[i], kPrintedResolution);
      EXPECT_NEAR(robot_back.setpoint_values[i], setpoint[i], kPrintedResolution);
    }
  }
}

TEST(RsiProtocolTest, AnswerHasTheDialectOfThePublicClients) {
  CorrectionDatagram correction;
  correction.correction << 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0;  // E1, A1..A6, E2
  correction.ipoc = 42;
  char buffer[kMaxDatagramSize];
  ASSERT_GT(FormatCorrection(correction, buffer, sizeof(buffer)), 0);
  EXPECT_STREQ(buffer,
               "<Sen Type=\"ImFree\"><AK A1=\"2.000000\" A2=\"3.000000\" A3=\"4.000000\" A4=\"5.000000\" "
               "A5=\"6.000000\" A6=\"7.000000\"/><EK E1=\"1.000000\" E2=\"8.000000\"/><IPOC>42</IPOC></Sen>");
}

TEST(RsiProtocolTest, AcceptsWhatThePublicClientsSend) {
  RsiParser parser;
  RobotDatagram robot;
  // The kuka_rsi_simulator's datagram (Python ElementTree: no declaration, str(float) numbers), with
  // external axes added: E1 and E2 are required by this project's 8-axis robot.
  const std::string simulator =
      "<Rob TYPE=\"KUKA\"><RIst X=\"0.0\" Y=\"0.0\" Z=\"0.0\" A=\"0.0\" B=\"0.0\" C=\"0.0\" />"
      "<RSol X=\"0.0\" Y=\"0.0\" Z=\"0.0\" A=\"0.0\" B=\"0.0\" C=\"0.0\" />"
      "<AIPos A1=\"0.0\" A2=\"-90.0\" A3=\"90.0\" A4=\"0.0\" A5=\"90.0\" A6=\"1e-05\" />"
      "<ASPos A1=\"0.0\" A2=\"-90.0\" A3=\"90.0\" A4=\"0.0\" A5=\"90.0\" A6=\"0.0\" />"
      "<EIPos E1=\"5000.0\" E2=\"1550.0\" E3=\"0.0\" E4=\"0.0\" E5=\"0.0\" E6=\"0.0\" />"
      "<Delay D=\"0\" /><IPOC>4</IPOC></Rob>";
  ASSERT_EQ(ParseRobotText(parser, simulator, &robot), RsiParseStatus::kOk);
  EXPECT_EQ(robot.ipoc, 4u);
  EXPECT_DOUBLE_EQ(robot.robot_values[2], -90.0);
  EXPECT_DOUBLE_EQ(robot.robot_values[6], 1e-5);
  EXPECT_DOUBLE_EQ(robot.robot_values[0], 5000.0);
  EXPECT_DOUBLE_EQ(robot.robot_values[7], 1550.0);
  EXPECT_FALSE(robot.has_setpoint);  // ASPos without ESPos
  // The simulator as published sends no external axes: this project cannot run without them.
  const std::string six_axes =
      "<Rob TYPE=\"KUKA\"><AIPos A1=\"0.0\" A2=\"-90.0\" A3=\"90.0\" A4=\"0.0\" A5=\"90.0\" A6=\"0.0\" />"
      "<Delay D=\"0\" /><IPOC>4</IPOC></Rob>";
  EXPECT_EQ(ParseRobotText(parser, six_axes, &robot), RsiParseStatus::kMissingField);
  // A pretty-printed datagram with a declaration, a comment, other order, the real controller's extra
  // elements (Tech, DiL, MACur), whitespace around IPOC.
  const std::string pretty =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<Rob TYPE=\"KUKA\">\n  <!-- from a KR C4 -->\n"
      "  <IPOC>\n    4294967296\n  </IPOC>\n  <Tech C11=\"0\" C12=\"0\" />\n  <DiL>0</DiL>\n"
      "  <MACur A1=\"0.1\" A2=\"0.2\" />\n  <EIPos E2=\"1500.5\" E1=\"200.25\" />\n"
      "  <AIPos A6=\"6\" A5=\"5\" A4=\"4\" A3=\"3\" A2=\"2\" A1=\"1\" />\n</Rob>\n";
  ASSERT_EQ(ParseRobotText(parser, pretty, &robot), RsiParseStatus::kOk);
  EXPECT_EQ(robot.ipoc, 4294967296ull);
  EXPECT_FALSE(robot.has_delay);
  for (int i = 1; i <= 6; ++i) EXPECT_DOUBLE_EQ(robot.robot_values[i], i);
  EXPECT_DOUBLE_EQ(robot.robot_values[0], 200.25);
  // kuka_rsi_hw_interface's answer (std::to_string numbers, AK only) lacks EK: our robot emulator
  // needs the external axes, so it refuses it as a missing field.
  CorrectionDatagram correction;
  const std::string hw_interface =
      "<Sen Type=\"ImFree\"><AK A1=\"0.000000\" A2=\"0.000000\" A3=\"0.000000\" A4=\"0.000000\" "
      "A5=\"0.000000\" A6=\"0.000000\" /><IPOC>4</IPOC></Sen>";
  EXPECT_EQ(ParseCorrectionText(parser, hw_interface, &correction), RsiParseStatus::kMissingField);
  const std::string with_ek = hw_interface.substr(0, hw_interface.find("<IPOC>")) +
                              "<EK E1=\"-1.500000\" E2=\"2.000000\" E3=\"9.0\"/><IPOC>4</IPOC></Sen>";
  ASSERT_EQ(ParseCorrectionText(parser, with_ek, &correction), RsiParseStatus::kOk);
  EXPECT_DOUBLE_EQ(correction.correction[0], -1.5);
  EXPECT_DOUBLE_EQ(correction.correction[7], 2.0);
}

TEST(RsiProtocolTest, EveryParseStatus) {
  RsiParser parser;
  RobotDatagram robot;
  robot.ipoc = 99;  // must stay unchanged on every failure
  auto expect = [&](const std::string& text, RsiParseStatus status) {
    EXPECT_EQ(ParseRobotText(parser, text, &robot), status) << text;
    if (status != RsiParseStatus::kOk) {
      EXPECT_EQ(robot.ipoc, 99u);
    }
  };
  auto replaced = [](std::string text, const std::string& from, const std::string& to) {
    const std::size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return text.replace(at, from.size(), to);
  };
  expect(kRobot + std::string(kMaxDatagramSize - kRobot.size() + 1, ' '), RsiParseStatus::kOversized);
  expect(kRobot + std::string(kMaxDatagramSize - kRobot.size(), ' '), RsiParseStatus::kOk);
  robot.ipoc = 99;
  expect("", RsiParseStatus::kMalformed);
  expect(kRobot.substr(0, kRobot.size() - 3), RsiParseStatus::kMalformed);  // truncated
  expect(replaced(replaced(kRobot, "<Rob", "<Bor"), "</Rob>", "</Bor>"), RsiParseStatus::kMalformed);
  expect(replaced(replaced(kRobot, "<Rob", "<Sen"), "</Rob>", "</Sen>"), RsiParseStatus::kMalformed);
  expect(kRobot + kRobot, RsiParseStatus::kMalformed);  // two roots
  expect(replaced(kRobot, " A3=\"3\"", ""), RsiParseStatus::kMissingField);
  expect(replaced(kRobot, " E2=\"1550\"", " E3=\"1\""), RsiParseStatus::kMissingField);
  expect(replaced(kRobot, "<IPOC>123456</IPOC>", ""), RsiParseStatus::kMissingField);
  expect(replaced(kRobot, "<Delay D=\"3\"/>", "<Delay/>"), RsiParseStatus::kMissingField);
  expect(replaced(kRobot, "AIPos", "aipos"), RsiParseStatus::kMissingField);  // names are case-sensitive
  for (const char* bad : {"nan", "inf", "-inf", "1e999", "0x10", "", " ", "1.2.3", "1e", "--1", "+-1", "1,5",
                          "e5", ".", "1 2", "infinity", "1e-400"}) {
    expect(replaced(kRobot, "A4=\"4e1\"", std::string("A4=\"") + bad + "\""), RsiParseStatus::kBadNumber);
  }
  for (const char* good : {"+1", "-.5", "5.", " 7 ", "1E+2", "0.000001", "-0"}) {
    expect(replaced(kRobot, "A4=\"4e1\"", std::string("A4=\"") + good + "\""), RsiParseStatus::kOk);
    robot.ipoc = 99;
  }
  for (const char* bad : {"-1", "+1", "1.0", "1e3", "18446744073709551616", "", "0x1", "1 2", "nan"}) {
    expect(replaced(kRobot, "<IPOC>123456</IPOC>", std::string("<IPOC>") + bad + "</IPOC>"),
           RsiParseStatus::kBadNumber);
    expect(replaced(kRobot, "D=\"3\"", std::string("D=\"") + bad + "\""), RsiParseStatus::kBadNumber);
  }
  expect(replaced(kRobot, "<IPOC>123456</IPOC>", "<IPOC>18446744073709551615</IPOC>"), RsiParseStatus::kOk);
  EXPECT_EQ(robot.ipoc, 18446744073709551615ull);
  EXPECT_STREQ(ToString(RsiParseStatus::kBadNumber), "bad_number");
}

// What a refused robot datagram still tells: the IPOC (to answer it), the Delay and the setpoint each
// where readable, positions NaN; nothing from XML that is not well formed or has no readable IPOC.
TEST(RsiProtocolTest, ReadRefusedKeepsWhatIsReadable) {
  RsiParser parser;
  const std::string setpoint =
      "<ASPos A1=\"1\" A2=\"2\" A3=\"3\" A4=\"4\" A5=\"5\" A6=\"6\"/><ESPos E1=\"4990\" E2=\"1549\"/>";
  std::string with_setpoint = kRobot;
  with_setpoint.insert(with_setpoint.find("<IPOC>"), setpoint);
  std::string nan_position = with_setpoint;
  nan_position.replace(nan_position.find("A1=\"1.5\""), 8, "A1=\"nan\"");
  RobotDatagram robot;
  ASSERT_NE(ParseRobotText(parser, nan_position, &robot), RsiParseStatus::kOk);
  {
    cms::testing::AllocationGuard guard;
    ASSERT_TRUE(parser.ReadRefused(nan_position.data(), nan_position.size(), &robot));
    EXPECT_EQ(guard.allocations(), 0) << guard.Report();
  }
  EXPECT_EQ(robot.ipoc, 123456u);
  EXPECT_TRUE(robot.has_delay);
  EXPECT_EQ(robot.delay, 3u);
  ASSERT_TRUE(robot.has_setpoint);
  EXPECT_EQ(robot.setpoint_values[0], 4990.0);  // [E1, A1..A6, E2]
  EXPECT_EQ(robot.setpoint_values[1], 1.0);
  EXPECT_EQ(robot.setpoint_values[7], 1549.0);
  EXPECT_TRUE(robot.robot_values.array().isNaN().all());

  // A bad setpoint or Delay is left out, the rest still read.
  std::string bad_setpoint = nan_position;
  bad_setpoint.replace(bad_setpoint.rfind("A3=\"3\""), 6, "A3=\"x\"");
  std::string bad_delay = nan_position;
  bad_delay.replace(bad_delay.find("D=\"3\""), 5, "D=\"-3\"");
  ASSERT_TRUE(parser.ReadRefused(bad_setpoint.data(), bad_setpoint.size(), &robot));
  EXPECT_FALSE(robot.has_setpoint);
  EXPECT_TRUE(robot.has_delay);
  ASSERT_TRUE(parser.ReadRefused(bad_delay.data(), bad_delay.size(), &robot));
  EXPECT_TRUE(robot.has_setpoint);
  EXPECT_FALSE(robot.has_delay);
  EXPECT_EQ(robot.delay, 0u);

  robot.ipoc = 99;  // unchanged when nothing is readable
  for (const std::string& text : {std::string(""), kRobot.substr(0, kRobot.size() - 3),
                                  std::string("<Rob><IPOC>x</IPOC></Rob>"), std::string("<Rob/>"),
                                  std::string("<Sen><IPOC>5</IPOC></Sen>")}) {
    EXPECT_FALSE(parser.ReadRefused(text.data(), text.size(), &robot)) << text;
    EXPECT_EQ(robot.ipoc, 99u);
  }
}

TEST(RsiProtocolTest, FormatRefusesWhatCannotBeParsedBack) {
  char buffer[kMaxDatagramSize];
  CorrectionDatagram correction;
  EXPECT_GT(FormatCorrection(correction, buffer, sizeof(buffer)), 0);
  EXPECT_EQ(FormatCorrection(correction, buffer, 40), -1);  // does not fit
  correction.correction[3] = std::nan("");
  EXPECT_EQ(FormatCorrection(correction, buffer, sizeof(buffer)), -1);
  correction.correction[3] = 1e9;
  EXPECT_EQ(FormatCorrection(correction, buffer, sizeof(buffer)), -1);
  RobotDatagram robot;
  robot.robot_values[7] = INFINITY;
  EXPECT_EQ(FormatRobot(robot, buffer, sizeof(buffer)), -1);
}

TEST(RsiProtocolTest, AxisMappingAndConfig) {
  RsiAxisMapping mapping;
  ConfigFile config = ConfigFile::Parse(
      "rsi.sign = 1, -1, 1, 1, -1, 1, 1, -1\nrsi.offset = 10, 90, 0, 0, 0, 0, 0, -1550\n", "<string>");
  ApplyRsiConfig(config, &mapping);
  config.CheckAllUsed();
  VecAxes q;
  q << 5.0, 1.571, -1.096, 0.747, 0.0, 0.349, 0.0, 1.55;
  VecAxes robot, back;
  mapping.ToRobot(q, &robot);
  EXPECT_DOUBLE_EQ(robot[0], 5010.0);
  EXPECT_NEAR(robot[1], -1.571 * 180.0 / M_PI + 90.0, 1e-12);
  EXPECT_NEAR(robot[7], -1550.0 - 1550.0, 1e-9);
  mapping.FromRobot(robot, &back);
  EXPECT_LT((back - q).cwiseAbs().maxCoeff(), 1e-12);
  VecAxes dq = VecAxes::LinSpaced(-0.4, 0.3), d_robot, d_back;
  mapping.DeltaToRobot(dq, &d_robot);
  mapping.DeltaFromRobot(d_robot, &d_back);
  EXPECT_LT((d_back - dq).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_DOUBLE_EQ(d_robot[4], -dq[4] * 180.0 / M_PI);

  ConfigFile bad = ConfigFile::Parse("rsi.sign = 1, 1, 1, 1, 1, 1, 1, 0.5\n", "bad.cfg");
  try {
    ApplyRsiConfig(bad, &mapping);
    FAIL() << "a sign of 0.5 was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("rsi.sign"), std::string::npos) << e.what();
  }
  ConfigFile short_offset = ConfigFile::Parse("rsi.offset = 1, 2\n", "short.cfg");
  EXPECT_THROW(ApplyRsiConfig(short_offset, &mapping), ConfigError);
}

TEST(RsiProtocolTest, ParseAndFormatNeverAllocate) {
  RsiParser parser;
  char buffer[kMaxDatagramSize + 1];
  RobotDatagram robot;
  CorrectionDatagram correction;
  correction.correction << 1, -2, 3, -4, 5, -6, 7, -8;
  // The worst case the arena is sized for: a datagram of kMaxDatagramSize bytes of tiny elements and
  // of tiny attributes.
  std::string elements = "<Rob>";
  while (elements.size() + 4 + 6 <= kMaxDatagramSize) elements += "<a/>";
  elements += "</Rob>";
  std::string attributes = "<Rob";
  for (;;) {
    const std::string attribute = " a" + std::to_string(attributes.size()) + "=''";
    if (attributes.size() + attribute.size() + 2 > kMaxDatagramSize) break;
    attributes += attribute;
  }
  attributes += "/>";
  std::string huge_number = kRobot;
  huge_number.replace(huge_number.find("4e1"), 3, "1" + std::string(1500, '0') + ".5e-1498");  // 1e1500 * 1e-1498
  ASSERT_LE(huge_number.size(), kMaxDatagramSize);
  ASSERT_LE(elements.size(), kMaxDatagramSize);
  ASSERT_LE(attributes.size(), kMaxDatagramSize);
  const std::uint64_t fallbacks = RsiArenaFallbackCount();
  for (int warm = 0; warm < 2; ++warm) {  // the first round also proves the arena is reused
    cms::testing::AllocationGuard guard;
    for (int i = 0; i < 100; ++i) {
      EXPECT_EQ(parser.ParseRobot(kRobot.data(), kRobot.size(), &robot), RsiParseStatus::kOk);
      EXPECT_EQ(parser.ParseRobot(elements.data(), elements.size(), &robot), RsiParseStatus::kMissingField);
      EXPECT_EQ(parser.ParseRobot(attributes.data(), attributes.size(), &robot),
                RsiParseStatus::kMissingField);
      EXPECT_EQ(parser.ParseRobot(kRobot.data(), kRobot.size() / 2, &robot), RsiParseStatus::kMalformed);
      EXPECT_EQ(parser.ParseRobot(huge_number.data(), huge_number.size(), &robot), RsiParseStatus::kOk);
      EXPECT_DOUBLE_EQ(robot.robot_values[4], 100.0);
      correction.ipoc = i;
      const int n = FormatCorrection(correction, buffer, sizeof(buffer));
      EXPECT_GT(n, 0);
      EXPECT_EQ(parser.ParseCorrection(buffer, n, &correction), RsiParseStatus::kOk);
      const int m = FormatRobot(robot, buffer, sizeof(buffer));
      EXPECT_GT(m, 0);
    }
    EXPECT_EQ(guard.allocations(), 0) << guard.Report();
  }
  EXPECT_EQ(RsiArenaFallbackCount(), fallbacks);
}

TEST(RsiProtocolTest, PugixmlOutsideAParserStillWorks) {
  // The process-wide allocator takes blocks from malloc outside a parse, so other pugixml documents
  // work, and may live across parses.
  pugi::xml_document outside;
  std::string big = "<r>";
  for (int i = 0; i < 5000; ++i) big += "<e n=\"" + std::to_string(i) + "\"/>";
  big += "</r>";
  {
    // The guard sees pugixml's allocations outside a parser: the zero count inside one is no blind spot.
    cms::testing::AllocationGuard guard;
    ASSERT_TRUE(outside.load_string(big.c_str()));
    // (Under AddressSanitizer malloc is not interposed and only operator new is counted.)
    if (cms::testing::MallocIsCounted()) {
      EXPECT_GT(guard.allocations(), 0);
    }
  }
  RsiParser parser;
  RobotDatagram robot;
  EXPECT_EQ(parser.ParseRobot(kRobot.data(), kRobot.size(), &robot), RsiParseStatus::kOk);
  EXPECT_EQ(std::string(outside.child("r").last_child().attribute("n").value()), "4999");
  outside.reset();
  EXPECT_EQ(parser.ParseRobot(kRobot.data(), kRobot.size(), &robot), RsiParseStatus::kOk);
  EXPECT_EQ(robot.ipoc, 123456u);
}

}  // namespace
}  // namespace cms::live
