// SurfacePoint construction: renormalised interpolated normals, inverse-transpose normal transform,
// mirrored winding, double-sided flips, shadow-ray origins.
#include "phongrt/shapes.h"
#include "phongrt/surface.h"
#include "test_util.h"

#include <glm/gtc/matrix_transform.hpp>
#include <cstring>
#include <gtest/gtest.h>

namespace phongrt {
namespace {

Scene single_triangle_scene(Mesh mesh, const Mat4& transform, bool double_sided = false) {
  Scene scene;
  scene.materials.push_back(test::plain_material(Color(0.5f), Color(0.0f), 32, double_sided));
  add_mesh_object(scene, std::move(mesh), transform, "tri");
  return scene;
}

Mesh flat_triangle_with_splayed_normals() {
  Mesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  mesh.normals = {glm::normalize(Vec3(1, 0, 1)), glm::normalize(Vec3(-1, 0, 1)), Vec3(0, 0, 1)};
  mesh.indices = {0, 1, 2};
  return mesh;
}

TEST(Surface, InterpolatedNormalIsRenormalised) {
  const Scene scene = single_triangle_scene(flat_triangle_with_splayed_normals(), Mat4(1.0f));
  // Halfway between n0 and n1 the blend is (0, 0, 1/√2): length 0.707 before renormalisation.
  const SurfacePoint sp = make_surface_point(scene, 0, 0, Vec2(0.5f, 0.0f), Vec3(0, 0, -1));
  EXPECT_NEAR(glm::length(sp.shading_normal), 1.0f, 1e-6f);
  EXPECT_NEAR(glm::length(sp.shading_normal - Vec3(0, 0, 1)), 0.0f, 1e-6f);
  EXPECT_NEAR(glm::length(sp.position - Vec3(0.5f, 0, 0)), 0.0f, 1e-6f);
  EXPECT_EQ(sp.geometric_normal, Vec3(0, 0, 1));
}

TEST(Surface, NormalsUnderNonUniformScaleAndShearStayPerpendicularToTheSurface) {
  // A sphere under shear and non-uniform scale. At a vertex p of the unit sphere, the surface's
  // tangents are M·t for t ⊥ p; the shading normal must be perpendicular to them.
  Mat4 m(1.0f);
  m[0] = Vec4(3.0f, 0.0f, 0.0f, 0.0f);
  m[1] = Vec4(1.2f, 0.7f, 0.0f, 0.0f);  // shear: y leans into x
  m[2] = Vec4(0.0f, 0.3f, 0.4f, 0.0f);
  const Scene scene = single_triangle_scene(make_icosphere(2, 1.0f), m);
  const Mesh& mesh = scene.meshes[0];
  int checked = 0;
  for (uint32_t prim = 0; prim < mesh.triangle_count(); prim += 7) {
    const Vec3 p = mesh.positions[mesh.indices[3 * prim]];
    const SurfacePoint sp = make_surface_point(scene, 0, prim, Vec2(0.0f), Vec3(0, 0, -1));  // vertex 0
    const Vec3 t1 = glm::normalize(glm::cross(p, std::abs(p.x) < 0.9f ? Vec3(1, 0, 0) : Vec3(0, 1, 0)));
    const Vec3 t2 = glm::cross(p, t1);
    for (const Vec3 t : {t1, t2}) {
      const Vec3 tangent = glm::normalize(Mat3(m) * t);
      EXPECT_NEAR(glm::dot(sp.shading_normal, tangent), 0.0f, 1e-5f);
    }
    ++checked;
  }
  EXPECT_GT(checked, 40);
  // Transforming the normal by M itself would be clearly wrong here: the test can tell the two apart.
  const Vec3 p = glm::normalize(Vec3(1, 1, 1));
  const Vec3 t = glm::normalize(glm::cross(p, Vec3(1, 0, 0)));
  EXPECT_GT(std::abs(glm::dot(glm::normalize(Mat3(m) * p), glm::normalize(Mat3(m) * t))), 0.1f);
}

TEST(Surface, MirroredTransformKeepsFrontFacesFront) {
  // CCW triangle facing +Z, mirrored in x: its true normal M^−T·(0,0,1) is still +Z, although the
  // mirrored vertices wind clockwise.
  Mesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  mesh.indices = {0, 1, 2};
  const Scene scene = single_triangle_scene(mesh, glm::scale(Mat4(1.0f), Vec3(-1, 1, 1)));
  EXPECT_TRUE(scene.instances[0].flips_winding);
  const SurfacePoint sp = make_surface_point(scene, 0, 0, Vec2(0.25f, 0.25f), Vec3(0, 0, -1));
  EXPECT_NEAR(glm::length(sp.geometric_normal - Vec3(0, 0, 1)), 0.0f, 1e-6f);
  EXPECT_EQ(sp.shading_normal, sp.geometric_normal);  // no normals: the face normal
  EXPECT_FALSE(sp.back_face);
}

TEST(Surface, DoubleSidedBackFaceTurnsNormalsToTheViewer) {
  const Scene two = single_triangle_scene(flat_triangle_with_splayed_normals(), Mat4(1.0f), true);
  const SurfacePoint sp = make_surface_point(two, 0, 0, Vec2(0.2f, 0.2f), Vec3(0, 0, 1));  // seen from −Z
  EXPECT_TRUE(sp.flipped);
  EXPECT_FALSE(sp.back_face);
  EXPECT_LT(sp.geometric_normal.z, 0.0f);
  EXPECT_LT(sp.shading_normal.z, 0.0f);
  const Scene one = single_triangle_scene(flat_triangle_with_splayed_normals(), Mat4(1.0f), false);
  const SurfacePoint single = make_surface_point(one, 0, 0, Vec2(0.2f, 0.2f), Vec3(0, 0, 1));
  EXPECT_TRUE(single.back_face);
  EXPECT_GT(single.shading_normal.z, 0.0f);
}

TEST(Surface, ShadowOffsetScalesWithCoordinateMagnitude) {
  Mesh near_mesh = make_plane(2, 2, 1);
  Mesh far_mesh = make_plane(2, 2, 1);
  Scene scene;
  scene.materials.push_back(test::plain_material(Color(0.5f)));
  add_mesh_object(scene, std::move(near_mesh), Mat4(1.0f), "near");
  add_mesh_object(scene, std::move(far_mesh), glm::translate(Mat4(1.0f), Vec3(1e4f, 0, 1e4f)), "far");
  const SurfacePoint a = make_surface_point(scene, 0, 0, Vec2(0.3f), Vec3(0, -1, 0));
  const SurfacePoint b = make_surface_point(scene, 1, 0, Vec2(0.3f), Vec3(0, -1, 0));
  EXPECT_NEAR(shadow_offset(b) / shadow_offset(a), 1e4f, 1.0f);
  // Far more than the float spacing at 1e4 (≈ 0.001), still small on the scale of the scene.
  EXPECT_GT(shadow_offset(b), 0.1f);
  EXPECT_LT(shadow_offset(b), 1.0f);
  const Vec3 up = shadow_ray_origin(b, Vec3(0, 1, 0)), down = shadow_ray_origin(b, Vec3(0, -1, 0));
  EXPECT_GT(up.y, b.position.y);
  EXPECT_LT(down.y, b.position.y);
}

TEST(Surface, TerminatorCorrectionLiftsTheOriginOntoTheSmoothSurface) {
  // On a coarse sphere a face's interior lies inside the sphere the normals describe; the shadow
  // origin is moved outwards. At an icosahedron's face centre (radius 0.795) each vertex tangent plane
  // lies 0.368 above it along that vertex's normal, so the lifted point is 1.368·P, radius 1.087.
  const Scene scene = single_triangle_scene(make_icosphere(0, 1.0f), Mat4(1.0f));
  const SurfacePoint sp = make_surface_point(scene, 0, 3, Vec2(1.0f / 3.0f), Vec3(0, 0, -1));
  const float flat_radius = glm::length(sp.position);
  const Vec3 origin = shadow_ray_origin(sp, sp.geometric_normal);
  EXPECT_NEAR(flat_radius, 0.7947f, 1e-3f);
  EXPECT_NEAR(glm::length(origin), 1.087f, 2e-3f);
  EXPECT_NEAR(glm::dot(glm::normalize(origin), glm::normalize(sp.position)), 1.0f, 1e-5f);
}

TEST(Surface, EveryLaneOfAPacketIsTheRecordOfItsHitAlone) {
  // A packet whose lanes switch between a sphere (identity, single-sided) and a mirrored, sheared box
  // (double-sided), with inactive lanes between them and rays from both sides: each active lane's record,
  // and its shadow-ray start, must be those of make_surface_point for that hit alone.
  Scene scene;
  scene.materials.push_back(test::plain_material(Color(0.5f)));
  scene.materials.push_back(test::plain_material(Color(0.2f), Color(0.4f), 16, true));
  add_mesh_object(scene, make_icosphere(1, 1.0f), Mat4(1.0f), "ball");
  Mesh box = make_box(Vec3(1.0f, 2.0f, 0.5f));
  box.material = 1;
  Mat4 skew = glm::scale(glm::translate(Mat4(1.0f), Vec3(3.0f, 0.0f, 0.0f)), Vec3(-1.0f, 1.5f, 1.0f));
  skew[1][0] = 0.3f;
  add_mesh_object(scene, std::move(box), skew, "box");
  int32_t active[kMaxLanes];
  uint32_t instance[kMaxLanes], primitive[kMaxLanes];
  Vec2 bary[kMaxLanes];
  Vec3 direction[kMaxLanes];
  for (int i = 0; i < kMaxLanes; ++i) {
    active[i] = i % 5 == 3 ? 0 : -1;
    instance[i] = (i / 2) % 2;  // runs of two lanes per instance
    primitive[i] = (7u * static_cast<uint32_t>(i) + 1u) % scene.meshes[scene.instances[instance[i]].mesh].triangle_count();
    bary[i] = Vec2(0.1f + 0.04f * static_cast<float>(i), 0.25f);
    direction[i] = Vec3(0.3f, -0.2f, i % 3 ? -1.0f : 1.0f);
  }
  SurfaceLanes lanes;
  make_surface_points(scene, kMaxLanes, active, instance, primitive, bary, direction, lanes);
  float lifted[3][kMaxLanes], offset[kMaxLanes];
  shadow_starts(lanes, kMaxLanes, lifted, offset);
  int flipped = 0;
  for (int i = 0; i < kMaxLanes; ++i) {
    if (!active[i]) continue;
    const SurfacePoint alone = make_surface_point(scene, instance[i], primitive[i], bary[i], direction[i]);
    const SurfacePoint lane = lanes.point(i);
    EXPECT_EQ(lane.position, alone.position) << "lane " << i;
    EXPECT_EQ(lane.geometric_normal, alone.geometric_normal) << "lane " << i;
    EXPECT_EQ(lane.shading_normal, alone.shading_normal) << "lane " << i;
    EXPECT_EQ(lane.barycentric, alone.barycentric) << "lane " << i;
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(lane.vertex_position[k], alone.vertex_position[k]) << "lane " << i;
      EXPECT_EQ(lane.vertex_normal[k], alone.vertex_normal[k]) << "lane " << i;
    }
    EXPECT_EQ(lane.uv[0], alone.uv[0]) << "lane " << i;
    EXPECT_EQ(lane.instance, alone.instance) << "lane " << i;
    EXPECT_EQ(lane.mesh, alone.mesh) << "lane " << i;
    EXPECT_EQ(lane.material, alone.material) << "lane " << i;
    EXPECT_EQ(lane.object, alone.object) << "lane " << i;
    EXPECT_EQ(lane.back_face, alone.back_face) << "lane " << i;
    EXPECT_EQ(lane.flipped, alone.flipped) << "lane " << i;
    EXPECT_EQ(Vec3(lifted[0][i], lifted[1][i], lifted[2][i]), lifted_position(alone)) << "lane " << i;
    EXPECT_EQ(offset[i], shadow_offset(alone)) << "lane " << i;
    flipped += alone.flipped ? 1 : 0;
  }
  EXPECT_GT(flipped, 0);  // some lanes saw the double-sided box from behind
}

TEST(Surface, EveryInstructionSetWritesTheSameRecords) {
  // make_surface_points' AVX-512 form loads a packet on untransformed instances with vector row loads and
  // permutes (uvs by gathers on one instance, lane by lane across several), writes a packet without hits with
  // vector stores, and falls back to the lane-by-lane gather for a transformed instance; its records must be the
  // baseline's, bit for bit, in every lane (inactive ones included): packets on one sphere with normals and both
  // uv sets, on a mesh without normals, on a double-sided plane seen from both sides, of 8 lanes, across the
  // untransformed instances (with and without normals and uvs, single- and double-sided), across instances one
  // of which is transformed (the fallback), all on one triangle (broadcast vertices) of a mesh with and one without
  // normals, on three and four triangles of one mesh (each triangle loaded once), and without any hit (a packet of
  // sky: every lane the unit triangle); and all of it again baked.
  if (!isa_supported(Isa::avx512)) GTEST_SKIP() << "this CPU has no AVX-512";
  Scene scene;
  scene.materials.push_back(test::plain_material(Color(0.5f)));
  scene.materials.push_back(test::plain_material(Color(0.2f), Color(0.4f), 16, true));
  Mesh ball = make_uv_sphere(12, 8, 2.0f);
  ball.uvs[1] = ball.uvs[0];
  for (Vec2& uv : ball.uvs[1]) uv = Vec2(uv.y * 3.0f, 1.0f - uv.x);
  add_mesh_object(scene, std::move(ball), Mat4(1.0f), "ball");
  Mesh faceted = make_icosphere(1, 1.0f);
  faceted.normals.clear();
  add_mesh_object(scene, std::move(faceted), Mat4(1.0f), "faceted");
  Mesh floor = make_plane(4.0f, 4.0f, 3);
  floor.material = 1;
  add_mesh_object(scene, std::move(floor), Mat4(1.0f), "floor");
  add_mesh_object(scene, make_box(Vec3(1.0f)), glm::translate(Mat4(1.0f), Vec3(0.0f, 3.0f, 0.0f)), "box");
  ASSERT_FALSE(scene.meshes[0].uvs[0].empty());
  // And the same scene baked: normals stored unit (Mesh::unit_normals), the box moved into world space.
  Scene baked_scene = scene;
  bake_single_instances(baked_scene);
  int compared = 0;
  for (const Scene* which : {&scene, &baked_scene}) {
    for (int lanes : {kMaxLanes, 8, 1}) {
      for (uint32_t case_index = 0; case_index < 11; ++case_index) {
        int32_t active[kMaxLanes];
        uint32_t instance[kMaxLanes], primitive[kMaxLanes];
        Vec2 bary[kMaxLanes];
        Vec3 direction[kMaxLanes];
        for (int i = 0; i < kMaxLanes; ++i) {
          const uint32_t lane = static_cast<uint32_t>(i);
          active[i] = case_index == 5 || (i + static_cast<int>(case_index)) % 6 == 5 ? 0 : -1;  // case 5: no hit
          // case 4 mixes all the instances, case 6 the three untransformed ones (in runs of one to three lanes)
          // cases 7 and 8 put every lane on one triangle of the sphere and of the mesh without normals, cases 9 and
          // 10 on three and on four (the few-triangles gather)
          instance[i] = case_index < 4   ? case_index
                        : case_index == 6 ? (lane * lane / 3) % 3
                        : case_index > 8  ? case_index - 9
                        : case_index > 6  ? case_index - 7
                                          : lane % 4;
          const size_t triangles = which->meshes[which->instances[instance[i]].mesh].triangle_count();
          const uint32_t few = case_index == 9 ? 23u + lane % 3u : 5u + lane / 5u;
          primitive[i] = static_cast<uint32_t>(
              (case_index > 8 ? few : case_index > 6 ? 23u : 37u * lane + 11u * case_index) % triangles);
          bary[i] = Vec2(0.05f * static_cast<float>(i % 9), 0.3f + 0.01f * static_cast<float>(i));
          direction[i] = Vec3(0.2f * static_cast<float>(i % 3) - 0.2f, i % 2 ? -1.0f : 1.0f, 0.1f);
        }
        SurfaceLanes baseline, avx512;
        std::memset(&baseline, 0xa5, sizeof baseline);  // unwritten bytes would differ
        std::memset(&avx512, 0x5a, sizeof avx512);
        make_surface_points(Isa::baseline, *which, lanes, active, instance, primitive, bary, direction, baseline);
        make_surface_points(Isa::avx512, *which, lanes, active, instance, primitive, bary, direction, avx512);
        EXPECT_EQ(std::memcmp(&baseline, &avx512, sizeof baseline), 0) << lanes << " lanes, case " << case_index;
        ++compared;
      }
    }
  }
  EXPECT_EQ(compared, 66);
}

TEST(Surface, NormalsBakedUnitGiveTheRecordsOfNormalsRenormalisedPerHit) {
  // bake_single_instances stores a mesh's normals as a hit record would renormalise them and sets unit_normals;
  // records then take them as they are. So the records of a baked mesh must be, bit for bit and in both instruction
  // sets, those of the same normals normalised once and renormalised per hit (unit_normals clear), which is what
  // every record did before. Normals of lengths 0.3 to 5 in perturbed directions: some of them, normalised once,
  // are not left alone by a second normalisation, so a bake that set the flag without renormalising fails here.
  Mesh raw = make_uv_sphere(16, 10, 1.5f);
  for (size_t v = 0; v < raw.normals.size(); ++v) {
    const float t = static_cast<float>(v);
    raw.normals[v] = (0.3f + std::fmod(0.37f * t, 4.7f)) * (raw.normals[v] + 0.01f * Vec3(std::sin(t), std::cos(3.0f * t), 0.5f));
  }
  Scene baked = single_triangle_scene(raw, Mat4(1.0f));
  bake_single_instances(baked);
  ASSERT_TRUE(baked.meshes[0].unit_normals);
  Scene once = single_triangle_scene(raw, Mat4(1.0f));
  for (Vec3& n : once.meshes[0].normals) n = safe_normalize(n, Vec3(0.0f));
  ASSERT_FALSE(once.meshes[0].unit_normals);
  int moved = 0;  // normals a second normalisation changes: the case the flag's bake must get right
  for (const Vec3& n : once.meshes[0].normals) moved += safe_normalize(n, n) != n ? 1 : 0;
  ASSERT_GT(moved, 0);

  const std::vector<Vec3> before = baked.meshes[0].normals;
  bake_single_instances(baked);  // baking again leaves them alone
  EXPECT_TRUE(baked.meshes[0].unit_normals);
  EXPECT_EQ(baked.meshes[0].normals, before);

  std::vector<Isa> isas = {Isa::baseline};
  if (isa_supported(Isa::avx512)) isas.push_back(Isa::avx512);
  const uint32_t triangles = static_cast<uint32_t>(raw.triangle_count());
  int compared = 0;
  for (const Isa isa : isas) {
    for (uint32_t first = 0; first < triangles; first += kMaxLanes) {
      int32_t active[kMaxLanes];
      uint32_t instance[kMaxLanes] = {}, primitive[kMaxLanes];
      Vec2 bary[kMaxLanes];
      Vec3 direction[kMaxLanes];
      for (int i = 0; i < kMaxLanes; ++i) {
        active[i] = i % 7 == 6 ? 0 : -1;
        primitive[i] = (first + static_cast<uint32_t>(i)) % triangles;
        bary[i] = Vec2(0.11f + 0.03f * static_cast<float>(i % 5), 0.2f + 0.02f * static_cast<float>(i % 4));
        direction[i] = Vec3(0.1f, -0.3f, -1.0f);
      }
      SurfaceLanes from_baked, from_once;
      make_surface_points(isa, baked, kMaxLanes, active, instance, primitive, bary, direction, from_baked);
      make_surface_points(isa, once, kMaxLanes, active, instance, primitive, bary, direction, from_once);
      for (int i = 0; i < kMaxLanes; ++i) {
        if (!active[i]) continue;
        const SurfacePoint a = from_baked.point(i), b = from_once.point(i);
        EXPECT_EQ(a.shading_normal, b.shading_normal) << "triangle " << primitive[i];
        for (int k = 0; k < 3; ++k) EXPECT_EQ(a.vertex_normal[k], b.vertex_normal[k]) << "triangle " << primitive[i];
        ++compared;
      }
    }
  }
  EXPECT_GT(compared, static_cast<int>(triangles) * 3 / 4);

  // A mesh placed twice, once as it is and once rotated and scaled: bake leaves it shared, and the records of both
  // placements must still be those of normals normalised once (a transformed hit transforms the stored normal
  // before renormalising it, so renormalising the stored one again would change its bits).
  const auto placed_twice = [&](const std::vector<Vec3>& normals) {
    Scene scene = single_triangle_scene(raw, Mat4(1.0f));
    scene.meshes[0].normals = normals;
    const Mat4 turned = glm::scale(glm::rotate(Mat4(1.0f), 0.7f, Vec3(0.3f, 1.0f, 0.2f)), Vec3(1.0f, 2.5f, 0.6f));
    scene.instances.push_back(make_instance(0, 0, turned));
    return scene;
  };
  Scene shared = placed_twice(raw.normals);
  bake_single_instances(shared);
  const Scene shared_once = placed_twice(once.meshes[0].normals);
  for (const Isa isa : isas) {
    for (uint32_t placement = 0; placement < 2; ++placement) {
      for (uint32_t first = 0; first < triangles; first += kMaxLanes) {
        int32_t active[kMaxLanes];
        uint32_t instance[kMaxLanes], primitive[kMaxLanes];
        Vec2 bary[kMaxLanes];
        Vec3 direction[kMaxLanes];
        for (int i = 0; i < kMaxLanes; ++i) {
          active[i] = -1;
          instance[i] = placement;
          primitive[i] = (first + static_cast<uint32_t>(i)) % triangles;
          bary[i] = Vec2(0.13f + 0.02f * static_cast<float>(i % 6), 0.3f);
          direction[i] = Vec3(-0.2f, 0.1f, -1.0f);
        }
        SurfaceLanes from_baked, from_once;
        make_surface_points(isa, shared, kMaxLanes, active, instance, primitive, bary, direction, from_baked);
        make_surface_points(isa, shared_once, kMaxLanes, active, instance, primitive, bary, direction, from_once);
        for (int i = 0; i < kMaxLanes; ++i) {
          const SurfacePoint a = from_baked.point(i), b = from_once.point(i);
          EXPECT_EQ(a.shading_normal, b.shading_normal) << "placement " << placement << ", triangle " << primitive[i];
          for (int k = 0; k < 3; ++k) {
            EXPECT_EQ(a.vertex_normal[k], b.vertex_normal[k]) << "placement " << placement << ", triangle " << primitive[i];
          }
        }
      }
    }
  }

  // A mesh with an unusable normal keeps the per-hit renormalisation (its fallback is the hit's face normal).
  Mesh holed = raw;
  holed.normals[5] = Vec3(0.0f);
  Scene with_hole = single_triangle_scene(holed, Mat4(1.0f));
  bake_single_instances(with_hole);
  EXPECT_FALSE(with_hole.meshes[0].unit_normals);
}

}  // namespace
}  // namespace phongrt
