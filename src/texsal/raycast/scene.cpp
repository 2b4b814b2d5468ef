#include "texsal/raycast/scene.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <utility>

#include "texsal/mesh/error.h"
#include "texsal/util/parallel.h"

namespace texsal {

namespace {

std::string device_error_text(RTCError e) {
  switch (e) {
    case RTC_ERROR_NONE:
      return "no error";
    case RTC_ERROR_INVALID_ARGUMENT:
      return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION:
      return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY:
      return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU:
      return "unsupported CPU";
    case RTC_ERROR_CANCELLED:
      return "cancelled";
    default:
      return "unknown error";
  }
}

void check_device(RTCDevice device, const char* what) {
  const RTCError e = rtcGetDeviceError(device);
  if (e != RTC_ERROR_NONE)
    throw Error(std::string("Embree: ") + what + ": " + device_error_text(e));
}

void to_rtc(const Ray& r, RTCRay* out) {
  out->org_x = r.origin.x();
  out->org_y = r.origin.y();
  out->org_z = r.origin.z();
  out->tnear = r.tnear;
  out->dir_x = r.dir.x();
  out->dir_y = r.dir.y();
  out->dir_z = r.dir.z();
  out->time = 0.f;
  out->tfar = r.tfar;
  out->mask = 0xFFFFFFFFu;
  out->id = 0;
  out->flags = 0;
}

}  // namespace

RaycastDevice::RaycastDevice(const std::string& config) {
  device_ = rtcNewDevice(config.empty() ? nullptr : config.c_str());
  if (!device_) {
    throw Error("Embree: cannot create a device (" + device_error_text(rtcGetDeviceError(nullptr)) +
                "); check that the CPU supports SSE2 and the config '" + config + "'");
  }
}
RaycastDevice::~RaycastDevice() {
  if (device_) rtcReleaseDevice(device_);
}
RaycastDevice::RaycastDevice(RaycastDevice&& other) noexcept
    : device_(std::exchange(other.device_, nullptr)) {}
RaycastDevice& RaycastDevice::operator=(RaycastDevice&& other) noexcept {
  if (this != &other) {
    if (device_) rtcReleaseDevice(device_);
    device_ = std::exchange(other.device_, nullptr);
  }
  return *this;
}

RaycastScene::RaycastScene(const RaycastDevice& device, const std::vector<float>& positions,
                           const std::vector<int32_t>& faces, const std::vector<int32_t>& face_uvs,
                           const std::vector<float>& uvs) {
  if (positions.size() % 3 != 0 || faces.size() % 3 != 0) {
    throw InvalidInputError("raycast: positions and faces must be #V x 3 and #F x 3 arrays");
  }
  const int64_t nv = static_cast<int64_t>(positions.size() / 3);
  const int64_t nf = static_cast<int64_t>(faces.size() / 3);
  vertices_.assign(positions.begin(), positions.end());
  vertices_.push_back(0.f);  // 16-byte reads of the last vertex stay inside the buffer
  indices_.resize(faces.size() + 1, 0);
  for (int64_t i = 0; i < 3 * nf; ++i) {
    if (faces[i] < 0 || faces[i] >= nv) {
      throw InvalidInputError("raycast: face " + std::to_string(i / 3) + " references vertex " +
                              std::to_string(faces[i]) + " but there are " + std::to_string(nv) +
                              " vertices");
    }
    indices_[i] = static_cast<uint32_t>(faces[i]);
  }
  num_faces_ = static_cast<int32_t>(nf);
  const int64_t nuv = static_cast<int64_t>(uvs.size() / 2);
  if (!uvs.empty() && face_uvs.size() == faces.size()) {
    corner_uvs_.assign(static_cast<size_t>(nf) * 6, 0.f);
    for (int64_t i = 0; i < 3 * nf; ++i) {
      const int32_t t = face_uvs[i];
      if (t >= 0 && t < nuv) {
        corner_uvs_[2 * i] = uvs[2 * t];
        corner_uvs_[2 * i + 1] = uvs[2 * t + 1];
      }
    }
  }
  build(device);
}

RaycastScene::RaycastScene(const RaycastDevice& device, const TexturedMesh& mesh)
    : RaycastScene(device, mesh.positions, mesh.faces, mesh.face_uvs, mesh.uvs) {}

void RaycastScene::build(const RaycastDevice& device) {
  RTCDevice d = device.get();
  scene_ = rtcNewScene(d);
  if (!scene_) check_device(d, "rtcNewScene");
  rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_HIGH);
  const size_t nf = static_cast<size_t>(num_faces_);
  if (nf > 0) {
    RTCGeometry g = rtcNewGeometry(d, RTC_GEOMETRY_TYPE_TRIANGLE);
    rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, vertices_.data(), 0,
                               3 * sizeof(float), (vertices_.size() - 1) / 3);
    rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, indices_.data(), 0,
                               3 * sizeof(uint32_t), nf);
    rtcCommitGeometry(g);
    rtcAttachGeometry(scene_, g);
    rtcReleaseGeometry(g);
  }
  rtcCommitScene(scene_);
  check_device(d, "building the BVH");
}

void RaycastScene::release() {
  if (scene_) rtcReleaseScene(scene_);
  scene_ = nullptr;
}
RaycastScene::~RaycastScene() {
  release();
}
// Moving the vectors keeps their heap buffers, so the shared Embree buffers stay valid.
RaycastScene::RaycastScene(RaycastScene&& other) noexcept
    : scene_(std::exchange(other.scene_, nullptr)),
      vertices_(std::move(other.vertices_)),
      indices_(std::move(other.indices_)),
      corner_uvs_(std::move(other.corner_uvs_)),
      num_faces_(std::exchange(other.num_faces_, 0)) {}
RaycastScene& RaycastScene::operator=(RaycastScene&& other) noexcept {
  if (this != &other) {
    release();
    scene_ = std::exchange(other.scene_, nullptr);
    vertices_ = std::move(other.vertices_);
    indices_ = std::move(other.indices_);
    corner_uvs_ = std::move(other.corner_uvs_);
    num_faces_ = std::exchange(other.num_faces_, 0);
  }
  return *this;
}

Hit RaycastScene::intersect(const Ray& ray) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  to_rtc(ray, &rh.ray);
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(scene_, &ctx, &rh);
  Hit h;
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return h;
  h.face = static_cast<int32_t>(rh.hit.primID);
  h.u = rh.hit.u;
  h.v = rh.hit.v;
  h.t = rh.ray.tfar;
  // Front: the counter-clockwise normal (p1-p0)x(p2-p0) faces the ray's origin.
  const uint32_t* f = indices_.data() + 3 * static_cast<size_t>(h.face);
  const Eigen::Map<const Eigen::Vector3f> p0(vertices_.data() + 3 * f[0]),
      p1(vertices_.data() + 3 * f[1]), p2(vertices_.data() + 3 * f[2]);
  h.front = (p1 - p0).cross(p2 - p0).dot(ray.dir) < 0.f;
  if (!corner_uvs_.empty()) {
    const float* c = corner_uvs_.data() + 6 * static_cast<size_t>(h.face);
    const float w0 = 1.f - h.u - h.v;
    h.uv = {w0 * c[0] + h.u * c[2] + h.v * c[4], w0 * c[1] + h.u * c[3] + h.v * c[5]};
  }
  return h;
}

bool RaycastScene::occluded(const Ray& ray) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRay r;
  to_rtc(ray, &r);
  rtcOccluded1(scene_, &ctx, &r);
  return r.tfar < 0.f;
}

std::vector<Hit> RaycastScene::intersect(const std::vector<Ray>& rays,
                                         const RaycastOptions& options) const {
  std::vector<Hit> hits(rays.size());
  parallel_chunks(static_cast<int64_t>(rays.size()), resolve_threads(options.threads),
                  options.grain, [&](int64_t b, int64_t e, int) {
                    for (int64_t i = b; i < e; ++i) hits[i] = intersect(rays[i]);
                  });
  return hits;
}

namespace {

// Fills an Embree packet of width W from rays[0..m) (m <= W; the idle lanes repeat the last ray and
// are masked off), casts it and writes out[0..m).
template <int W, typename Packet, typename Cast>
void cast_packet(const Ray* rays, int m, uint8_t* out, Cast&& cast) {
  alignas(64) Packet packet;
  alignas(64) int valid[W];
  for (int k = 0; k < W; ++k) {
    valid[k] = k < m ? -1 : 0;
    const Ray& r = rays[std::min(k, m - 1)];
    packet.org_x[k] = r.origin.x();
    packet.org_y[k] = r.origin.y();
    packet.org_z[k] = r.origin.z();
    packet.tnear[k] = r.tnear;
    packet.dir_x[k] = r.dir.x();
    packet.dir_y[k] = r.dir.y();
    packet.dir_z[k] = r.dir.z();
    packet.time[k] = 0.f;
    packet.tfar[k] = r.tfar;
    packet.mask[k] = 0xFFFFFFFFu;
    packet.id[k] = static_cast<unsigned>(k);
    packet.flags[k] = 0;
  }
  cast(valid, &packet);
  for (int k = 0; k < m; ++k) out[k] = packet.tfar[k] < 0.f ? 1 : 0;
}

}  // namespace

void RaycastScene::occluded_packets(const Ray* rays, int64_t n, uint8_t* out, bool coherent) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags =
      coherent ? RTC_INTERSECT_CONTEXT_FLAG_COHERENT : RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
  // A packet costs about as much as its width whatever the number of active lanes: the tail goes
  // into the narrowest packet that holds it.
  for (int64_t b = 0; b < n; b += 16) {
    const int m = static_cast<int>(std::min<int64_t>(16, n - b));
    if (m == 1) {
      out[b] = occluded(rays[b]) ? 1 : 0;
    } else if (m <= 4) {
      cast_packet<4, RTCRay4>(rays + b, m, out + b,
                              [&](const int* v, RTCRay4* p) { rtcOccluded4(v, scene_, &ctx, p); });
    } else if (m <= 8) {
      cast_packet<8, RTCRay8>(rays + b, m, out + b,
                              [&](const int* v, RTCRay8* p) { rtcOccluded8(v, scene_, &ctx, p); });
    } else {
      cast_packet<16, RTCRay16>(rays + b, m, out + b, [&](const int* v, RTCRay16* p) {
        rtcOccluded16(v, scene_, &ctx, p);
      });
    }
  }
}

std::vector<uint8_t> RaycastScene::occluded(const std::vector<Ray>& rays,
                                            const RaycastOptions& options) const {
  std::vector<uint8_t> out(rays.size(), 0);
  parallel_chunks(static_cast<int64_t>(rays.size()), resolve_threads(options.threads),
                  options.grain, [&](int64_t b, int64_t e, int) {
                    occluded_packets(rays.data() + b, e - b, out.data() + b, options.coherent);
                  });
  return out;
}

}  // namespace texsal
