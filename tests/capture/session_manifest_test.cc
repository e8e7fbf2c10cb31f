// Sessions that cannot be opened say why: the folder, the file, the field.
#include <functional>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "capture/session_reader.h"
#include "tests/capture/session_test_util.h"

namespace hanimcap::capture {
namespace {

using namespace capture::testing;
using nlohmann::json;

class SessionManifestTest : public TempDirTest {
 protected:
  void SetUp() override {
    TempDirTest::SetUp();
    WriteSession(dir_ / "s",
                 Manifest({Camera("cam0", 16, 12, PixelFormat::kGray8), Camera("cam1", 16, 12, PixelFormat::kMjpeg)}),
                 2);
    good_ = json::parse(ReadBytes(dir_ / "s" / "session.json"));
  }

  // The SessionError message from opening the session, or "(opened)" when it opens.
  std::string OpenError() {
    try {
      SessionReader reader((dir_ / "s").string());
    } catch (const SessionError& e) {
      return e.what();
    }
    return "(opened)";
  }

  std::string WithManifest(const json& j) {
    const std::string text = j.dump();
    WriteBytes(dir_ / "s" / "session.json", std::vector<uint8_t>(text.begin(), text.end()));
    return OpenError();
  }

  json good_;
};

TEST_F(SessionManifestTest, TheGoodOneOpens) { EXPECT_EQ(OpenError(), "(opened)"); }

TEST_F(SessionManifestTest, MalformedFieldsAreNamed) {
  struct Case {
    std::function<void(json&)> edit;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {[](json& j) { j.erase("cameras"); }, "session.json: cameras: missing"},
      {[](json& j) { j["cameras"] = json::array(); }, "cameras: empty"},
      {[](json& j) { j["cameras"] = "cam0"; }, "cameras: expected an array"},
      {[](json& j) { j["cameras"][1]["width"] = "wide"; }, "cameras[1].width: expected a positive integer"},
      {[](json& j) { j["cameras"][0]["height"] = -3; }, "cameras[0].height: expected a positive integer"},
      {[](json& j) { j["cameras"][0]["fps"] = 0; }, "cameras[0].fps: expected a positive number"},
      {[](json& j) { j["cameras"][0].erase("name"); }, "cameras[0].name: missing"},
      {[](json& j) { j["cameras"][1]["name"] = "cam0"; }, "cameras[1].name: duplicate camera name"},
      {[](json& j) { j["cameras"][0]["pixel_format"] = "RGB3"; }, "cameras[0].pixel_format: \"RGB3\" is not one of"},
      {[](json& j) { j["cameras"][0]["file"] = "../cam0.frames"; }, "cameras[0].file:"},
      {[](json& j) { j["cameras"][1]["file"] = "cam0.frames"; }, "cameras[1].file:"},
      {[](json& j) { j["format"] = "something-else"; }, "format: expected \"hanimcap-session\""},
      {[](json& j) { j.erase("version"); }, "version: missing"},
      {[](json& j) { j["version"] = 99; }, "version: unsupported version 99"},
      {[](json& j) { j["rig"] = 5; }, "rig: expected a string"},
  };
  for (const Case& c : cases) {
    json j = good_;
    c.edit(j);
    const std::string error = WithManifest(j);
    EXPECT_NE(error.find(c.expected), std::string::npos) << "expected \"" << c.expected << "\", got: " << error;
    EXPECT_NE(error.find("session.json"), std::string::npos) << error;
  }
}

TEST_F(SessionManifestTest, UnknownFieldsAreIgnored) {
  json j = good_;
  j["comment"] = "from a later version";
  j["cameras"][0]["exposure_us"] = 2000;
  EXPECT_EQ(WithManifest(j), "(opened)");
}

TEST_F(SessionManifestTest, NotJson) {
  WriteBytes(dir_ / "s" / "session.json", {'{', '"', 'f'});
  EXPECT_NE(OpenError().find("session.json: not valid JSON"), std::string::npos) << OpenError();
}

TEST_F(SessionManifestTest, MissingThings) {
  fs::remove(dir_ / "s" / "cam1.frames");
  EXPECT_NE(OpenError().find("cam1.frames of camera \"cam1\": missing"), std::string::npos) << OpenError();
  fs::remove(dir_ / "s" / "session.json");
  EXPECT_NE(OpenError().find("session.json: missing"), std::string::npos) << OpenError();
  fs::remove_all(dir_ / "s");
  EXPECT_NE(OpenError().find("session folder " + (dir_ / "s").string() + " does not exist"), std::string::npos)
      << OpenError();
}

TEST_F(SessionManifestTest, FrameFileOfAnotherCamera) {
  json j = good_;
  j["cameras"][0]["width"] = 32;  // the file header says 16
  const std::string error = WithManifest(j);
  EXPECT_NE(error.find(
                "cam0.frames: this frame file is camera \"cam0\" GREY 16x12 but session.json says \"cam0\" GREY 32x12"),
            std::string::npos)
      << error;
}

}  // namespace
}  // namespace hanimcap::capture
