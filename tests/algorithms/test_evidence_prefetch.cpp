#include <gtest/gtest.h>

#include <chrono>
#include <future>
#include <thread>

#include "depal/algorithms/box_hypothesis.hpp"
#include "depal/algorithms/detect3d.hpp"
#include "depal/algorithms/evidence_prefetch.hpp"
#include "depal/sim/eval3d.hpp"
#include "support/evidence_expect.hpp"

namespace depal::algo {
namespace {

using test::expect_same_evidence;

struct Scene {
  sim::Scenario3d s;
  ModelDatabase db;
  Detect3dConfig config;
  Detect3dResult features;
  FaceRegionResult regions;
};

Scene scene(sim::SensorKind sensor, sim::SceneKind kind, std::uint64_t seed) {
  Scene out{sim::simulate_scenario(kind, sensor, seed), {}, {}, {}, {}};
  out.db = build_model_database(out.s.models);
  out.config = sim::detection_config_for(out.s);
  out.features = detect_features(out.s.cloud, out.config);
  out.regions =
      find_face_regions(out.features.cloud_detect, out.features.edges, out.config.regions);
  return out;
}

// The rays the detector uses for the scene: the sweep's vertical beams or the camera's rays (the
// simulated clouds are z up).
SensorRays rays_of(sim::SensorKind sensor, const Scene& sc) {
  return sensor == sim::SensorKind::sweep ? SensorRays::parallel(-Vec3::UnitZ())
                                          : sc.config.rays_cloud;
}

// The same verified boxes: poses, the evidence they were verified on.
void expect_same_boxes(const RecognitionResult& a, const RecognitionResult& b) {
  ASSERT_EQ(a.boxes.size(), b.boxes.size());
  for (size_t i = 0; i < a.boxes.size(); ++i) {
    EXPECT_EQ(a.boxes[i].box.T_world_box.matrix(), b.boxes[i].box.T_world_box.matrix());
    EXPECT_EQ(a.boxes[i].coverage, b.boxes[i].coverage);
    EXPECT_EQ(a.boxes[i].plane_rms_mm, b.boxes[i].plane_rms_mm);
    EXPECT_EQ(a.boxes[i].min_side_support, b.boxes[i].min_side_support);
  }
}

TEST(EvidencePrefetch, GivesMeasureBoxsResultWhateverWasPredicted) {
  // Hypotheses of the first scene vertices: every other one asked for, one never predicted, one
  // vertex skipped; each answer must equal measure_box's.
  const Scene sc = scene(sim::SensorKind::sweep, sim::SceneKind::neat, 5);
  const SensorRays rays = SensorRays::parallel(-Vec3::UnitZ());
  const EvidenceConfig& config = sc.config.recognition.evidence;
  std::vector<EvidencePrefetch::Request> requests;
  const auto& vertices = sc.features.vertices;
  ASSERT_GE(vertices.size(), 3u);
  for (int vi = 0; vi < 3; ++vi)
    for (int l = 0; l < 4; ++l)
      if (const auto h = make_hypothesis(vertices[static_cast<size_t>(vi)], sc.db, l)) {
        OrientedBox box;
        box.T_world_box = h->T_scene_model;
        box.size_mm = sc.db.models[static_cast<size_t>(sc.db.lfs[static_cast<size_t>(l)].model)]
                          .model.size_mm;
        requests.push_back({box, vertices[static_cast<size_t>(vi)].pixel, vi});
      }
  ASSERT_GE(requests.size(), 8u);
  for (const bool parallel : {true, false}) {
    const std::vector<double> lengths = ray_lengths(sc.features.cloud_detect, rays);
    EvidencePrefetch prefetch(sc.features.cloud_detect, rays, config, lengths, requests,
                              static_cast<int>(vertices.size()), parallel);
    EvidenceWorkspace ws, fresh;
    int asked = 0, measured = 0;
    for (size_t k = 0; k < requests.size(); k += 2) {
      const auto& r = requests[k];
      if (r.vertex == 1) {
        prefetch.skip_vertex(1);
        continue;
      }
      expect_same_evidence(
          prefetch.measure(r.box, r.seed_pixel, ws),
          measure_box(sc.features.cloud_detect, r.box, r.seed_pixel, rays, config, fresh));
      ++asked;
      ++measured;
    }
    // Not predicted: a shifted pose, then a request already passed over.
    OrientedBox shifted = requests[0].box;
    shifted.T_world_box.translation().x() += 5.0;
    for (const OrientedBox& b : {shifted, requests[1].box})
      expect_same_evidence(
          prefetch.measure(b, requests[0].seed_pixel, ws),
          measure_box(sc.features.cloud_detect, b, requests[0].seed_pixel, rays, config, fresh));
    EXPECT_GT(asked, 2);
    if (!parallel) {
      EXPECT_EQ(prefetch.measured_ahead(), 0);
    }
    EXPECT_LE(prefetch.measured_ahead(), measured);
  }
}

// The same decisions: counts, refusals, boxes and every traced hypothesis.
void expect_same_recognition(const RecognitionResult& a, const RecognitionResult& b) {
  EXPECT_EQ(a.evidence_tests, b.evidence_tests);
  EXPECT_EQ(a.hypotheses, b.hypotheses);
  EXPECT_EQ(a.region_hypotheses, b.region_hypotheses);
  EXPECT_EQ(a.rejections, b.rejections);
  expect_same_boxes(a, b);
  ASSERT_EQ(a.trace.size(), b.trace.size());
  for (size_t i = 0; i < a.trace.size(); ++i) {
    EXPECT_EQ(a.trace[i].box.T_world_box.matrix(), b.trace[i].box.T_world_box.matrix());
    EXPECT_EQ(a.trace[i].stage, b.trace[i].stage);
    EXPECT_EQ(a.trace[i].rejection, b.trace[i].rejection);
    EXPECT_EQ(a.trace[i].coverage, b.trace[i].coverage);
    EXPECT_EQ(a.trace[i].side_support, b.trace[i].side_support);
  }
}

TEST(EvidencePrefetch, RequestsAppendedLaterGiveMeasureBoxsResult) {
  // The first half of the requests given, the rest appended while the first are asked for
  // (the worker waits for them); every answer equals measure_box's.
  const Scene sc = scene(sim::SensorKind::camera, sim::SceneKind::jumbled, 3);
  const SensorRays rays = rays_of(sim::SensorKind::camera, sc);
  const EvidenceConfig& config = sc.config.recognition.evidence;
  const auto& vertices = sc.features.vertices;
  std::vector<EvidencePrefetch::Request> requests;
  for (size_t vi = 0; vi < vertices.size() && requests.size() < 12; ++vi)
    if (const auto h = make_hypothesis(vertices[vi], sc.db, 0)) {
      OrientedBox box;
      box.T_world_box = h->T_scene_model;
      box.size_mm = sc.db.models[static_cast<size_t>(sc.db.lfs[0].model)].model.size_mm;
      requests.push_back({box, vertices[vi].pixel, static_cast<int>(vi)});
    }
  ASSERT_GE(requests.size(), 6u);
  const std::vector<double> lengths = ray_lengths(sc.features.cloud_detect, rays);
  const size_t half = requests.size() / 2;
  for (const bool parallel : {true, false}) {
    EvidencePrefetch prefetch(
        sc.features.cloud_detect, rays, config, lengths,
        std::vector<EvidencePrefetch::Request>(requests.begin(), requests.begin() + half),
        static_cast<int>(vertices.size()), parallel, nullptr, true);
    EvidenceWorkspace ws, fresh;
    for (size_t k = 0; k < requests.size(); ++k) {
      if (k == 1)
        prefetch.append_last(
            std::vector<EvidencePrefetch::Request>(requests.begin() + half, requests.end()));
      const auto& r = requests[k];
      expect_same_evidence(
          prefetch.measure(r.box, r.seed_pixel, ws),
          measure_box(sc.features.cloud_detect, r.box, r.seed_pixel, rays, config, fresh));
    }
    if (!parallel) {
      EXPECT_EQ(prefetch.measured_ahead(), 0);
    }
  }
}

TEST(EvidencePrefetch, RegionsFoundMeanwhileGiveTheSameRecognition) {
  // detect_boxes finds the face regions on another thread while recognition tests the vertex
  // hypotheses: whenever they become ready (at once, or after the vertex pass has begun), the
  // result equals recognition given the regions, on two threads and serial.
  for (auto sensor : {sim::SensorKind::sweep, sim::SensorKind::camera}) {
    const Scene sc = scene(sensor, sim::SceneKind::jumbled, 3);
    const SensorRays rays = rays_of(sensor, sc);
    const FaceRegionResult& regions = sc.regions;
    ASSERT_GT(regions.regions.size(), 0u);
    RecognitionConfig config = sc.config.recognition;
    const RecognitionResult given = recognise_boxes(sc.features.cloud_detect, sc.features.vertices,
                                                    sc.db, rays, config, regions.regions);
    EXPECT_GT(given.boxes.size(), 0u);
    EXPECT_GT(given.region_hypotheses, 0);
    for (const bool parallel : {true, false})
      for (const int delay_ms : {0, 5}) {
        config.parallel = parallel;
        const std::shared_future<FaceRegionResult> later =
            std::async(std::launch::async, [&] {
              std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
              return regions;
            }).share();
        const RecognitionResult r = recognise_boxes(sc.features.cloud_detect, sc.features.vertices,
                                                    sc.db, rays, config, later);
        expect_same_recognition(given, r);
        EXPECT_GE(r.regions_wait_us, 0.0);
      }
  }
}

TEST(EvidencePrefetch, RecognitionOnTwoThreadsEqualsTheSerialOne) {
  // The benchmark scenes (bench_detect.cpp): 5 and 3 boxes among 35 and 188 image tests.
  for (auto sensor : {sim::SensorKind::sweep, sim::SensorKind::camera}) {
    const Scene sc = scene(sensor, sim::SceneKind::jumbled, 3);
    const SensorRays rays = rays_of(sensor, sc);
    const FaceRegionResult& regions = sc.regions;
    RecognitionConfig config = sc.config.recognition;
    config.parallel = true;
    // Whether the worker gets a core in time to measure ahead is up to the scheduler (on a
    // loaded machine it may not, in one run; at load ~10 five runs were once not enough): up to
    // 50 runs, until one measured ahead.
    RecognitionResult a;
    for (int run = 0; run < 50 && a.tests_measured_ahead == 0; ++run)
      a = recognise_boxes(sc.features.cloud_detect, sc.features.vertices, sc.db, rays, config,
                          regions.regions);
    config.parallel = false;
    const RecognitionResult b = recognise_boxes(sc.features.cloud_detect, sc.features.vertices,
                                                sc.db, rays, config, regions.regions);
    EXPECT_GT(a.boxes.size(), 0u);
    EXPECT_GT(a.tests_measured_ahead, 0);
    EXPECT_EQ(b.tests_measured_ahead, 0);
    expect_same_recognition(a, b);
  }
}

TEST(EvidencePrefetch, MeasurementsStoppedAtTheFirstRefusalDecideAsFullOnes) {
  // RecognitionConfig::trace_evidence false (the default): an image test stops at the first
  // test that refuses before the side tests. The decisions (boxes, refusals and their reasons,
  // trace stages) equal those of full measurements; the trace's evidence too wherever the side
  // tests were reached.
  for (auto sensor : {sim::SensorKind::sweep, sim::SensorKind::camera}) {
    const Scene sc = scene(sensor, sim::SceneKind::jumbled, 3);
    const SensorRays rays = rays_of(sensor, sc);
    const FaceRegionResult& regions = sc.regions;
    RecognitionConfig config = sc.config.recognition;
    config.trace_evidence = true;
    const RecognitionResult full = recognise_boxes(sc.features.cloud_detect, sc.features.vertices,
                                                   sc.db, rays, config, regions.regions);
    config.trace_evidence = false;
    const RecognitionResult fast = recognise_boxes(sc.features.cloud_detect, sc.features.vertices,
                                                   sc.db, rays, config, regions.regions);
    EXPECT_GT(full.boxes.size(), 0u);
    EXPECT_EQ(full.evidence_tests, fast.evidence_tests);
    EXPECT_EQ(full.rejections, fast.rejections);
    expect_same_boxes(full, fast);
    ASSERT_EQ(full.trace.size(), fast.trace.size());
    int stopped = 0;
    for (size_t i = 0; i < full.trace.size(); ++i) {
      const HypothesisRecord &a = full.trace[i], &b = fast.trace[i];
      EXPECT_EQ(a.box.T_world_box.matrix(), b.box.T_world_box.matrix());
      EXPECT_EQ(a.stage, b.stage);
      EXPECT_EQ(a.rejection, b.rejection);
      EXPECT_EQ(a.contradiction_fraction, b.contradiction_fraction);
      const bool before_sides = a.rejection && *a.rejection < Rejection::kSideSupport;
      stopped += before_sides;
      if (!before_sides) {
        EXPECT_EQ(a.coverage, b.coverage);
        EXPECT_EQ(a.plane_rms_mm, b.plane_rms_mm);
        EXPECT_EQ(a.side_support, b.side_support);
      }
    }
    EXPECT_GT(stopped, 0);
  }
}

}  // namespace
}  // namespace depal::algo
