#include "capture/session_format.h"

#include <cstring>

#include <nlohmann/json.hpp>

#include "capture/crc32c.h"

namespace hanimcap::capture {
namespace {

using nlohmann::json;

// ---- little-endian fields, byte by byte so the host's byte order and alignment do not matter --

void PutU32(uint8_t* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = uint8_t(v >> (8 * i));
}
void PutU64(uint8_t* p, uint64_t v) {
  for (int i = 0; i < 8; ++i) p[i] = uint8_t(v >> (8 * i));
}
uint32_t GetU32(const uint8_t* p) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= uint32_t(p[i]) << (8 * i);
  return v;
}
uint64_t GetU64(const uint8_t* p) {
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= uint64_t(p[i]) << (8 * i);
  return v;
}

uint32_t Fourcc(PixelFormat format) {
  const char* n = PixelFormatName(format);
  return uint32_t(uint8_t(n[0])) | uint32_t(uint8_t(n[1])) << 8 | uint32_t(uint8_t(n[2])) << 16 |
         uint32_t(uint8_t(n[3])) << 24;
}

// ---- manifest fields ----------------------------------------------------------------------------

[[noreturn]] void Fail(const std::string& source, const std::string& field, const std::string& what) {
  throw SessionError(source + ": " + field + ": " + what);
}

const json& Field(const json& object, const char* key, const std::string& path, const std::string& source) {
  const auto it = object.find(key);
  if (it == object.end()) Fail(source, path + key, "missing");
  return *it;
}

std::string String(const json& object, const char* key, const std::string& path, const std::string& source,
                   bool required) {
  const auto it = object.find(key);
  if (it == object.end()) {
    if (required) Fail(source, path + key, "missing");
    return "";
  }
  if (!it->is_string()) Fail(source, path + key, "expected a string");
  return it->get<std::string>();
}

int PositiveInt(const json& object, const char* key, const std::string& path, const std::string& source) {
  const json& v = Field(object, key, path, source);
  if (!v.is_number_integer() || v.get<int64_t>() <= 0 || v.get<int64_t>() > 1 << 20)
    Fail(source, path + key, "expected a positive integer, got " + v.dump());
  return v.get<int>();
}

}  // namespace

// ---- manifest -------------------------------------------------------------------------------------

bool IsPlainFileName(const std::string& name) {
  return !name.empty() && name[0] != '.' && name.find('/') == std::string::npos &&
         name.find('\\') == std::string::npos && name.find('\0') == std::string::npos;
}

std::string ManifestToJson(const SessionManifest& m) {
  json cameras = json::array();
  for (const SessionCamera& c : m.cameras) {
    cameras.push_back({{"name", c.info.name},
                       {"file", c.file},
                       {"width", c.info.width},
                       {"height", c.info.height},
                       {"fps", c.info.fps},
                       {"pixel_format", PixelFormatName(c.info.format)},
                       {"device", c.info.device}});
  }
  json j = {{"format", kSessionFormatName},
            {"version", m.version},
            {"created_by", m.created_by},
            {"created", m.created},
            {"cameras", cameras}};
  if (!m.rig.empty()) j["rig"] = m.rig;
  if (!m.markers.empty()) j["markers"] = m.markers;
  if (!m.truth.empty()) j["truth"] = m.truth;
  return j.dump(2) + "\n";
}

SessionManifest ParseManifest(const std::string& text, const std::string& source) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    throw SessionError(source + ": not valid JSON: " + e.what());
  }
  if (!j.is_object()) throw SessionError(source + ": expected a JSON object");
  if (String(j, "format", "", source, true) != kSessionFormatName)
    Fail(source, "format", std::string("expected \"") + kSessionFormatName + "\", got " + j["format"].dump());
  SessionManifest m;
  const json& version = Field(j, "version", "", source);
  if (!version.is_number_integer()) Fail(source, "version", "expected an integer, got " + version.dump());
  m.version = version.get<int>();
  if (m.version < 1 || m.version > kSessionVersion)
    Fail(source, "version",
         "unsupported version " + version.dump() + " (this build reads 1 to " + std::to_string(kSessionVersion) + ")");
  m.created_by = String(j, "created_by", "", source, false);
  m.created = String(j, "created", "", source, false);
  m.rig = String(j, "rig", "", source, false);
  m.markers = String(j, "markers", "", source, false);
  m.truth = String(j, "truth", "", source, false);

  const json& cameras = Field(j, "cameras", "", source);
  if (!cameras.is_array()) Fail(source, "cameras", "expected an array");
  if (cameras.empty()) Fail(source, "cameras", "empty (a session has at least one camera)");
  for (size_t i = 0; i < cameras.size(); ++i) {
    const std::string path = "cameras[" + std::to_string(i) + "].";
    const json& c = cameras[i];
    if (!c.is_object()) Fail(source, "cameras[" + std::to_string(i) + "]", "expected an object");
    SessionCamera cam;
    cam.info.name = String(c, "name", path, source, true);
    if (cam.info.name.empty()) Fail(source, path + "name", "empty");
    for (const SessionCamera& other : m.cameras)
      if (other.info.name == cam.info.name)
        Fail(source, path + "name", "duplicate camera name \"" + cam.info.name + "\"");
    cam.file = String(c, "file", path, source, true);
    if (!IsPlainFileName(cam.file))
      Fail(source, path + "file", "\"" + cam.file + "\" is not a plain file name inside the session folder");
    cam.info.width = PositiveInt(c, "width", path, source);
    cam.info.height = PositiveInt(c, "height", path, source);
    const json& fps = Field(c, "fps", path, source);
    if (!fps.is_number() || !(fps.get<double>() > 0) || fps.get<double>() > 1e6)
      Fail(source, path + "fps", "expected a positive number, got " + fps.dump());
    cam.info.fps = fps.get<double>();
    const std::string format = String(c, "pixel_format", path, source, true);
    const auto pf = ParsePixelFormat(format);
    if (!pf) Fail(source, path + "pixel_format", "\"" + format + "\" is not one of MJPG, GREY");
    cam.info.format = *pf;
    cam.info.device = String(c, "device", path, source, false);
    m.cameras.push_back(std::move(cam));
  }
  for (size_t i = 0; i < m.cameras.size(); ++i)
    for (size_t k = 0; k < i; ++k)
      if (m.cameras[i].file == m.cameras[k].file)
        Fail(source, "cameras[" + std::to_string(i) + "].file",
             "\"" + m.cameras[i].file + "\" is also the file of " + m.cameras[k].info.name);
  return m;
}

// ---- frame file header ------------------------------------------------------------------------

std::vector<uint8_t> EncodeFileHeader(const FrameFileHeader& h) {
  const size_t crc_at = kFileHeaderFixedSize + h.camera_name.size();
  std::vector<uint8_t> out(crc_at + 4);
  std::memcpy(out.data(), kFrameFileMagic, 8);
  PutU32(&out[8], h.version);
  PutU32(&out[12], uint32_t(out.size()));
  PutU32(&out[16], Fourcc(h.format));
  PutU32(&out[20], h.width);
  PutU32(&out[24], h.height);
  PutU32(&out[28], uint32_t(h.camera_name.size()));
  std::memcpy(out.data() + kFileHeaderFixedSize, h.camera_name.data(), h.camera_name.size());
  PutU32(&out[crc_at], Crc32c(out.data(), crc_at));
  return out;
}

bool DecodeFileHeader(const uint8_t* data, size_t size, FrameFileHeader* h, size_t* header_size, std::string* error) {
  if (size < kFileHeaderFixedSize + 4) {
    *error = "file header incomplete (" + std::to_string(size) + " bytes)";
    return false;
  }
  if (std::memcmp(data, kFrameFileMagic, 8) != 0) {
    *error = "not a hanimcap frame file (bad magic)";
    return false;
  }
  const uint32_t total = GetU32(data + 12);
  const uint32_t name_size = GetU32(data + 28);
  if (name_size > kMaxCameraNameSize || total != kFileHeaderFixedSize + name_size + 4) {
    *error = "file header sizes are inconsistent";
    return false;
  }
  if (size < total) {
    *error = "file header incomplete (" + std::to_string(size) + " of " + std::to_string(total) + " bytes)";
    return false;
  }
  if (Crc32c(data, total - 4) != GetU32(data + total - 4)) {
    *error = "file header checksum mismatch";
    return false;
  }
  h->version = GetU32(data + 8);
  if (h->version != kFrameFileVersion) {
    *error = "unsupported frame file version " + std::to_string(h->version);
    return false;
  }
  const uint32_t fourcc = GetU32(data + 16);
  if (fourcc == Fourcc(PixelFormat::kMjpeg)) {
    h->format = PixelFormat::kMjpeg;
  } else if (fourcc == Fourcc(PixelFormat::kGray8)) {
    h->format = PixelFormat::kGray8;
  } else {
    *error = "unknown pixel format fourcc " + std::to_string(fourcc);
    return false;
  }
  h->width = GetU32(data + 20);
  h->height = GetU32(data + 24);
  h->camera_name.assign(reinterpret_cast<const char*>(data) + kFileHeaderFixedSize, name_size);
  *header_size = total;
  return true;
}

// ---- record header ----------------------------------------------------------------------------

const char* RecordHeaderStatusText(RecordHeaderStatus status) {
  switch (status) {
    case RecordHeaderStatus::kOk:
      return "ok";
    case RecordHeaderStatus::kBadMagic:
      return "no record magic";
    case RecordHeaderStatus::kBadSize:
      return "unsupported record header size";
    case RecordHeaderStatus::kBadChecksum:
      return "record header checksum mismatch";
    case RecordHeaderStatus::kPayloadTooLarge:
      return "implausible payload size";
  }
  return "?";
}

void EncodeRecordHeader(const RecordHeader& h, uint8_t* out) {
  std::memcpy(out, kRecordMagic, 4);
  PutU32(out + 4, uint32_t(kRecordHeaderSize));
  PutU64(out + 8, h.seq);
  PutU64(out + 16, uint64_t(h.t_ns));
  PutU64(out + 24, uint64_t(h.host_t_ns));
  PutU32(out + 32, h.flags);
  PutU32(out + 36, h.payload_size);
  PutU32(out + 40, h.payload_crc);
  PutU32(out + 44, Crc32c(out, 44));
}

RecordHeaderStatus DecodeRecordHeader(const uint8_t* in, RecordHeader* h) {
  if (std::memcmp(in, kRecordMagic, 4) != 0) return RecordHeaderStatus::kBadMagic;
  if (Crc32c(in, 44) != GetU32(in + 44)) return RecordHeaderStatus::kBadChecksum;
  // Checked after the checksum: a valid checksum over another size means a newer format.
  if (GetU32(in + 4) != kRecordHeaderSize) return RecordHeaderStatus::kBadSize;
  if (GetU32(in + 36) > kMaxPayloadSize) return RecordHeaderStatus::kPayloadTooLarge;
  h->seq = GetU64(in + 8);
  h->t_ns = int64_t(GetU64(in + 16));
  h->host_t_ns = int64_t(GetU64(in + 24));
  h->flags = GetU32(in + 32);
  h->payload_size = GetU32(in + 36);
  h->payload_crc = GetU32(in + 40);
  return RecordHeaderStatus::kOk;
}

}  // namespace hanimcap::capture
