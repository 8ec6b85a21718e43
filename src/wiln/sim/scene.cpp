#include "wiln/sim/scene.hpp"

#include <embree3/rtcore.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "wiln/core/error.hpp"
#include "wiln/sim/world.hpp"

namespace wiln::sim {

struct Scene::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::vector<Material> materials;  // by geometry id
  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

Scene::Scene(const World& world) : impl_(std::make_unique<Impl>()) { build(world.meshes()); }
Scene::Scene(const std::vector<std::pair<Material, TriangleMesh>>& meshes) : impl_(std::make_unique<Impl>()) {
  build(meshes);
}
Scene::~Scene() = default;

void Scene::build(const std::vector<std::pair<Material, TriangleMesh>>& meshes) {
  impl_->device = rtcNewDevice(nullptr);
  if (!impl_->device) throw Error("sim: cannot create an Embree device (error " + std::to_string(rtcGetDeviceError(nullptr)) + ")");
  impl_->scene = rtcNewScene(impl_->device);
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);  // built once, cast millions of times
  for (const auto& [material, mesh] : meshes) {
    if (mesh.triangles.empty()) continue;
    RTCGeometry g = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    // Embree reads vertex buffers 16 bytes at a time: rtcSetNewGeometryBuffer pads as required.
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                          3 * sizeof(float), mesh.vertices.size()));
    for (size_t i = 0; i < mesh.vertices.size(); ++i) std::memcpy(v + 3 * i, mesh.vertices[i].data(), 3 * sizeof(float));
    auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                              3 * sizeof(unsigned), mesh.triangles.size()));
    std::memcpy(idx, mesh.triangles.data(), mesh.triangles.size() * 3 * sizeof(unsigned));
    rtcCommitGeometry(g);
    const unsigned id = rtcAttachGeometry(impl_->scene, g);
    rtcReleaseGeometry(g);
    if (impl_->materials.size() <= id) impl_->materials.resize(id + 1, Material::Snow);
    impl_->materials[id] = material;
    triangles_ += mesh.triangles.size();
  }
  rtcCommitScene(impl_->scene);
  if (rtcGetDeviceError(impl_->device) != RTC_ERROR_NONE) throw Error("sim: Embree scene build failed");
}

void Scene::cast(Packet& p, float tnear, float tfar) const {
  RTCRayHit16 rh;
  alignas(64) int valid[16];
  for (int i = 0; i < 16; ++i) {
    const bool on = i < p.count;
    valid[i] = on ? -1 : 0;
    rh.ray.org_x[i] = on ? p.ox[i] : 0;
    rh.ray.org_y[i] = on ? p.oy[i] : 0;
    rh.ray.org_z[i] = on ? p.oz[i] : 0;
    rh.ray.dir_x[i] = on ? p.dx[i] : 1;
    rh.ray.dir_y[i] = on ? p.dy[i] : 0;
    rh.ray.dir_z[i] = on ? p.dz[i] : 0;
    rh.ray.tnear[i] = tnear;
    rh.ray.tfar[i] = tfar;
    rh.ray.time[i] = 0;
    rh.ray.mask[i] = 0xFFFFFFFFu;
    rh.ray.id[i] = static_cast<unsigned>(i);
    rh.ray.flags[i] = 0;
    rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
  }
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  rtcIntersect16(valid, impl_->scene, &ctx, &rh);
  for (int i = 0; i < p.count; ++i) {
    const unsigned gid = rh.hit.geomID[i];
    if (gid == RTC_INVALID_GEOMETRY_ID) {
      p.range[i] = std::numeric_limits<float>::infinity();
      p.cos_incidence[i] = 0;
      p.material[i] = Material::Count;
      continue;
    }
    p.range[i] = rh.ray.tfar[i];
    p.material[i] = impl_->materials[gid];
    const Eigen::Vector3f n(rh.hit.Ng_x[i], rh.hit.Ng_y[i], rh.hit.Ng_z[i]);
    const float nn = n.norm();
    p.cos_incidence[i] = nn > 0 ? std::abs(n.dot(Eigen::Vector3f(p.dx[i], p.dy[i], p.dz[i]))) / nn : 1.0f;
  }
}

float Scene::cast(const Eigen::Vector3f& o, const Eigen::Vector3f& d, float tfar, Material* material) const {
  RTCRayHit rh;
  rh.ray.org_x = o.x();
  rh.ray.org_y = o.y();
  rh.ray.org_z = o.z();
  rh.ray.dir_x = d.x();
  rh.ray.dir_y = d.y();
  rh.ray.dir_z = d.z();
  rh.ray.tnear = 0;
  rh.ray.tfar = tfar;
  rh.ray.time = 0;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  rtcIntersect1(impl_->scene, &ctx, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::numeric_limits<float>::infinity();
  if (material) *material = impl_->materials[rh.hit.geomID];
  return rh.ray.tfar;
}

}  // namespace wiln::sim
