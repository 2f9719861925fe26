// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "procedural_scenes.h"

#include <functional>

#include <OpenImageIO/strutil.h>
#include <openvdb/tools/Prune.h>
#include <tbb/parallel_for.h>

#include "common/spelling.h"
#include "lights/directional_light.h"
#include "lights/environment_light.h"
#include "noise.h"

namespace gk {

namespace {

float smoothstep(float e0, float e1, float x)
{
    float t = std::clamp((x - e0) / (e1 - e0), 0.0f, 1.0f);
    return t * t * (3 - 2 * t);
}

/// Polynomial smooth minimum (Quilez): merges cloud puffs without creases.
float smooth_min(float a, float b, float k)
{
    float h = std::clamp(0.5f + 0.5f * (b - a) / k, 0.0f, 1.0f);
    return b + (a - b) * h - k * h * (1 - h);
}

/// Cumulus: merged puffs displaced by billowy fBm, with a flat base. The
/// edge is crisp at the sunlit top and soft at the base. `time` (0 for the
/// still) advects the displacement through the puffs: the cloud's edge
/// boils and drifts while its body stays.
float cloud_density(const Vec3& p, float time = 0)
{
    struct Puff {
        Vec3 c;
        float r;
    };
    static const Puff puffs[] = {
        {{0.0f, -0.05f, 0.0f}, 0.52f},     {{-0.48f, -0.15f, 0.08f}, 0.38f},
        {{0.46f, -0.12f, -0.06f}, 0.40f},  {{0.08f, 0.32f, 0.02f}, 0.36f},
        {{-0.24f, 0.22f, -0.16f}, 0.30f},  {{0.32f, 0.18f, 0.20f}, 0.28f},
        {{-0.70f, -0.28f, -0.05f}, 0.22f}, {{0.72f, -0.27f, 0.1f}, 0.22f},
    };
    float d = 1e9f;
    for (const Puff& puff : puffs)
        d = smooth_min(d, (p - puff.c).length() - puff.r, 0.12f);
    if (d > 0.3f) return 0;
    // Coarse billows drift with the wind; the fine ones also rise.
    const Vec3 wind = Vec3(0.35f, 0.05f, 0.1f) * time;
    const Vec3 rise = Vec3(0.2f, 0.45f, -0.1f) * time;
    d += 0.18f * fbm((p - wind) * 2.6f, 3) +
         0.05f * fbm((p - wind - rise) * 9.0f + Vec3(3.1f), 3);
    d                = std::max(d, -(p.y + 0.42f) * 1.5f); // flat base
    float edge_width = 0.22f - 0.2f * smoothstep(-0.4f, 0.35f, p.y);
    float density    = std::clamp(-d / edge_width, 0.0f, 1.0f);
    return density * (0.75f + 0.25f * fbm(p * 5.0f + Vec3(7.7f), 2));
}

/// Smoke: a plume that rises, widens, drifts and thins, domain-warped by
/// turbulence that grows with height, with fine wisps near the top.
float smoke_density(const Vec3& p)
{
    float height = std::clamp((p.y + 0.95f) / 1.9f, 0.0f, 1.0f); // 0 at the source
    if (p.y < -0.95f || p.y > 0.95f) return 0;
    float turbulence = 0.05f + 0.3f * height;
    Vec3 warp(fbm(p * 2.2f, 3), fbm(p * 2.2f + Vec3(5.2f), 3),
              fbm(p * 2.2f + Vec3(9.4f), 3));
    Vec3 q   = p + warp * turbulence;
    float cx = 0.18f * std::sin(2.2f * q.y + 0.5f), cz = 0.1f * std::cos(1.7f * q.y);
    float radius = 0.12f + 0.38f * height;
    float dist   = std::hypot(q.x - cx, q.z - cz) / radius;
    if (dist >= 1) return 0;
    float core  = std::pow(1 - dist, 0.8f);
    float wisps = smoothstep(-0.25f, 0.25f, fbm(q * 7.0f, 4) + 0.45f - 0.45f * height);
    float thin  = 1 - 0.6f * height;
    return std::clamp(core * thin * wisps * 1.6f, 0.0f, 1.0f);
}

openvdb::FloatGrid::Ptr voxelise(const std::function<float(const Vec3&)>& density,
                                 int resolution, const Box3& extent)
{
    float voxel  = (extent.max - extent.min)[extent.majorAxis()] / float(resolution);
    auto grid_of = [voxel] {
        auto grid = openvdb::FloatGrid::create(0.0f);
        grid->setName("density");
        grid->setGridClass(openvdb::GRID_FOG_VOLUME);
        grid->setTransform(openvdb::math::Transform::createLinearTransform(voxel));
        return grid;
    };
    openvdb::Coord lo(int(std::floor(extent.min.x / voxel)),
                      int(std::floor(extent.min.y / voxel)),
                      int(std::floor(extent.min.z / voxel)));
    openvdb::Coord hi(int(std::ceil(extent.max.x / voxel)),
                      int(std::ceil(extent.max.y / voxel)),
                      int(std::ceil(extent.max.z / voxel)));
    // Slabs of 8 voxels in z (one leaf deep) in parallel, each into its own
    // grid; they share no voxel, so merging them is moving their leaves.
    const int first_slab = lo.z() >> 3, slabs = (hi.z() >> 3) - first_slab + 1;
    std::vector<openvdb::FloatGrid::Ptr> parts(static_cast<size_t>(slabs));
    tbb::parallel_for(0, slabs, [&](int s) {
        parts[size_t(s)] = grid_of();
        auto accessor    = parts[size_t(s)]->getAccessor();
        const int z0     = std::max(lo.z(), (first_slab + s) * 8);
        const int z1     = std::min(hi.z(), (first_slab + s) * 8 + 7);
        for (int k = z0; k <= z1; ++k)
            for (int j = lo.y(); j <= hi.y(); ++j)
                for (int i = lo.x(); i <= hi.x(); ++i) {
                    float value = density(Vec3(float(i), float(j), float(k)) * voxel);
                    if (value > 1e-4f) accessor.setValue(openvdb::Coord(i, j, k), value);
                }
    });
    auto grid = grid_of();
    for (const auto& part : parts)
        grid->tree().merge(part->tree());
    openvdb::tools::prune(grid->tree());
    return grid;
}

SceneDesc common_scene(const std::string& name)
{
    SceneDesc desc;
    desc.name   = name;
    desc.lights = {std::make_shared<DirectionalLight>(Vec3(-0.5f, -1.0f, -0.3f),
                                                      RGB(3.0f, 2.9f, 2.7f)),
                   std::make_shared<EnvironmentLight>(RGB(0.25f, 0.3f, 0.4f))};
    return desc;
}

/// The extent the built-in cloud is voxelised over.
const Box3 kCloudExtent(Vec3(-1.0f, -0.5f, -0.6f), Vec3(1.0f, 0.75f, 0.6f));

/// cloud-anim: the cloud evolving over 48 frames while the camera orbits it
/// by 24 degrees, a key per frame so that the motion AOVs are exact.
constexpr int kAnimFirstFrame = 1, kAnimLastFrame = 48;

SceneDesc animated_cloud_scene(SceneDesc desc, int resolution)
{
    desc.name = "cloud-anim";
    desc.render.frames =
        std::to_string(kAnimFirstFrame) + "-" + std::to_string(kAnimLastFrame);
    desc.grid_for_frame = [resolution](int frame) {
        const float time =
            float(frame - kAnimFirstFrame) / (kAnimLastFrame - kAnimFirstFrame);
        return voxelise([time](const Vec3& p) { return cloud_density(p, time); },
                        resolution, kCloudExtent);
    };
    const Vec3 start   = desc.camera.position - desc.camera.target;
    const float radius = std::hypot(start.x, start.z);
    for (int frame = kAnimFirstFrame; frame <= kAnimLastFrame; ++frame) {
        const float angle = (-12.0f + 24.0f * float(frame - kAnimFirstFrame) /
                                          (kAnimLastFrame - kAnimFirstFrame)) *
                            kPi / 180.0f;
        const Vec3 position = desc.camera.target + Vec3(radius * std::sin(angle), start.y,
                                                        radius * std::cos(angle));
        desc.camera_keys.position.add(frame, position);
        desc.camera_keys.target.add(frame, desc.camera.target);
        desc.camera_keys.up.add(frame, desc.camera.up);
        desc.camera_keys.fov_degrees.add(frame, desc.camera.fov_degrees);
    }
    return desc;
}

} // namespace

std::vector<std::string> builtin_scene_names()
{
    return {"cloud", "smoke", "cloud-anim"};
}

openvdb::FloatGrid::Ptr make_builtin_grid(const std::string& name, int resolution)
{
    openvdb::initialize();
    if (name == "cloud" || name == "cloud-anim")
        return voxelise([](const Vec3& p) { return cloud_density(p); }, resolution,
                        kCloudExtent);
    if (name == "smoke")
        return voxelise(smoke_density, resolution,
                        Box3(Vec3(-0.7f, -1.0f, -0.6f), Vec3(0.7f, 1.0f, 0.6f)));
    throw SceneError("unknown built-in scene '" + name +
                     "' (built-in: cloud, smoke, cloud-anim)" +
                     did_you_mean(name, builtin_scene_names()));
}

SceneDesc builtin_scene(const std::string& name, int resolution)
{
    if (name == "cloud-anim") {
        SceneDesc still = builtin_scene("cloud", resolution);
        // The still is frame 1; each frame voxelises its own grid.
        still.medium.grid_data = nullptr;
        return animated_cloud_scene(still, resolution);
    }
    SceneDesc desc        = common_scene(name);
    desc.medium.grid_data = make_builtin_grid(name, resolution);
    desc.medium.grid      = "density";
    if (name == "cloud") {
        desc.medium.density_scale = 40;
        desc.medium.albedo        = RGB(0.95f);
        desc.medium.g             = 0.6f;
    } else {
        desc.medium.density_scale = 60;
        desc.medium.albedo        = RGB(0.85f, 0.85f, 0.82f);
        desc.medium.g             = 0.4f;
    }
    return desc;
}

} // namespace gk
