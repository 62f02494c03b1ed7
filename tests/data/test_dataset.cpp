#include <gtest/gtest.h>

#include <cctype>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "data_test_util.hpp"
#include "pickahead/data/dataset.hpp"

namespace pickahead {
namespace {

namespace fs = std::filesystem;
using test::DataTest;
using test::exec_sql;
using test::make_bin_image;
using test::make_episode_info;
using test::make_record;
using test::query_text;
using test::runtime_error_message;

class DatasetFile : public DataTest {};
using test::AnyEngine;
INSTANTIATE_TEST_SUITE_P(Engines, AnyEngine, test::engine_values(), test::engine_name);

std::string lowercase(std::string text) {
  for (char& c : text) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return text;
}

std::vector<std::uint8_t> read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void expect_same_geometry(const OrthographicImage& a, const OrthographicImage& b) {
  EXPECT_EQ(a.width(), b.width());
  EXPECT_EQ(a.height(), b.height());
  EXPECT_EQ(a.pixel_density(), b.pixel_density());
  EXPECT_EQ(a.depth_min_m(), b.depth_min_m());
  EXPECT_EQ(a.depth_max_m(), b.depth_max_m());
  EXPECT_EQ(a.camera().x, b.camera().x);
  EXPECT_EQ(a.camera().y, b.camera().y);
  EXPECT_EQ(a.camera().z, b.camera().z);
  EXPECT_EQ(a.camera().a, b.camera().a);
}

TEST_F(DatasetFile, NewFileHasSchemaMetaAndWalMode) {
  const std::string file = path("new.db");
  {
    Dataset dataset = Dataset::open(file, OpenMode::create_or_open);
    EXPECT_EQ(dataset.path(), file);
    EXPECT_FALSE(dataset.read_only());
    EXPECT_EQ(dataset.meta_value("schema_version"), std::to_string(dataset_schema_version));
    EXPECT_EQ(dataset.meta_value("pickahead_version"), "0.1.0");
    const std::optional<std::string> created = dataset.meta_value("created_at");
    ASSERT_TRUE(created.has_value());
    EXPECT_EQ(created->size(), std::string("2024-01-01T00:00:00.000Z").size()) << *created;
    EXPECT_EQ(dataset.collection_config(), nlohmann::json::object());
    EXPECT_FALSE(dataset.meta_value("no_such_key").has_value());
    EXPECT_EQ(dataset.action_count(), 0);
    EXPECT_EQ(dataset.integrity_check(), "ok");
  }
  EXPECT_EQ(query_text(file, "PRAGMA journal_mode"), "wal");
  EXPECT_EQ(query_text(file, "PRAGMA application_id"), std::to_string(0x50694b61));
  EXPECT_EQ(query_text(file, "SELECT count(*) FROM sqlite_master WHERE type = 'index' AND name IN "
                             "('actions_episode_step', 'actions_primitive')"),
            "2");
}

TEST_P(AnyEngine, CollectionConfigRoundTrip) {
  const std::string file = location("config");
  const nlohmann::json config = {{"objects", "blocks"}, {"count", 40}, {"epsilon", 0.1}, {"nested", {{"a", 1}}}};
  {
    Dataset dataset = Dataset::open(file, OpenMode::create_or_open);
    dataset.set_collection_config({{"old", true}});
    dataset.set_collection_config(config);  // replaces, does not add a second row
  }
  const Dataset dataset = Dataset::open(file, OpenMode::read_only);
  EXPECT_EQ(dataset.collection_config(), config);
}

TEST_P(AnyEngine, EpisodesRoundTripIncludingFullRangeSeeds) {
  const std::string file = location("episodes");
  EpisodeInfo big = make_episode_info();
  big.seed = std::numeric_limits<std::uint64_t>::max();  // does not fit SQLite's signed integers as is
  big.policy = "epsilon_greedy";
  {
    Dataset dataset = Dataset::open(file, OpenMode::create_or_open);
    EXPECT_EQ(dataset.begin_episode(make_episode_info()), 1);
    EXPECT_EQ(dataset.begin_episode(big), 2);
    EpisodeInfo negative = make_episode_info();
    negative.object_count = -1;
    EXPECT_THROW(dataset.begin_episode(negative), std::invalid_argument);
  }
  const std::vector<Episode> episodes = Dataset::open(file, OpenMode::read_only).episodes();
  ASSERT_EQ(episodes.size(), 2u);
  EXPECT_EQ(episodes[0].id, 1);
  EXPECT_EQ(episodes[0].info.object_set, "blocks");
  EXPECT_EQ(episodes[0].info.object_count, 40);
  EXPECT_EQ(episodes[0].info.seed, 7u);
  EXPECT_EQ(episodes[0].info.policy, "random");
  EXPECT_FALSE(episodes[0].started_at.empty());
  EXPECT_EQ(episodes[1].info.seed, std::numeric_limits<std::uint64_t>::max());
  EXPECT_EQ(episodes[1].info.policy, "epsilon_greedy");
}

TEST_P(AnyEngine, ImageRoundTripIsExactForEverySixteenBitValue) {
  // 256 x 256 pixels hold each of the 65536 codes once, in a shuffled order so that PNG filters see
  // hard cases too.
  std::vector<std::uint16_t> codes(65536);
  for (std::size_t k = 0; k < codes.size(); ++k) codes[k] = static_cast<std::uint16_t>(k);
  std::shuffle(codes.begin(), codes.end(), std::mt19937(3));
  OrthographicImage image(256, 256, 2000.0, 0.2, 0.5, CameraPose{0.125, -0.5, 0.45, 1.25});
  image.from_u16(codes);
  ASSERT_EQ(image.to_u16(), codes) << "the image module's encode(decode(v)) must be the identity";

  const std::string file = location("codes");
  std::int64_t id = 0;
  {
    Dataset dataset = Dataset::open(file, OpenMode::create_or_open);
    id = dataset.store_image(image);
  }
  const Dataset dataset = Dataset::open(file, OpenMode::read_only);
  const OrthographicImage loaded = dataset.load_image(id);
  expect_same_geometry(loaded, image);
  EXPECT_EQ(loaded.to_u16(), codes);
}

TEST_P(AnyEngine, BinImageRoundTripIsExact) {
  const OrthographicImage image = make_bin_image(5);
  Dataset dataset = Dataset::open(location("bin"), OpenMode::create_or_open);
  const std::int64_t id = dataset.store_image(image);
  const OrthographicImage loaded = dataset.load_image(id);
  expect_same_geometry(loaded, image);
  EXPECT_EQ(loaded.to_u16(), image.to_u16());
  EXPECT_EQ(loaded.at(0, 10), 0.0f) << "missing measurements stay missing";
  EXPECT_THROW(dataset.store_image(OrthographicImage()), std::invalid_argument);
}

TEST_P(AnyEngine, ActionRoundTripKeepsEveryField) {
  const std::string file = location("actions");
  const OrthographicImage before = make_bin_image(1);
  const OrthographicImage after = make_bin_image(2);

  ActionRecord full = make_record(1, 0, Primitive::shift_y, 0.375);
  full.action.pose = {0.123456789, -0.0625, 0.0175, -1.5};
  full.action.bin = 1;
  full.outcome.refused_collision = true;
  full.outcome.final_opening_m = 0.0123;
  full.outcome.objects_moved_to_other_bin = 2;
  full.outcome.objects_lost = 1;
  full.outcome.physics_reset = true;
  full.outcome.robot_time_s = 4.5;
  full.cumulative_robot_time_s = 12.25;
  full.estimated_reward = 0.625;
  full.estimated_sigma = 0.125;
  full.policy = "epsilon_greedy";
  full.epsilon = 0.1;
  const ActionRecord bare = make_record(1, 1, Primitive::grasp_086, 1.0);  // no estimates, no epsilon

  RecordedIds first;
  std::int64_t second_id = 0;
  {
    Dataset dataset = Dataset::open(file, OpenMode::create_or_open);
    ASSERT_EQ(dataset.begin_episode(make_episode_info()), 1);
    first = dataset.record_action(full, before, after);
    ActionRecord chained = bare;
    chained.image_before_id = first.image_after_id;
    chained.image_after_id = first.image_before_id;  // both stored already
    second_id = dataset.record_action(chained);
  }
  const Dataset dataset = Dataset::open(file, OpenMode::read_only);
  const std::vector<ActionRecord> actions = dataset.actions();
  ASSERT_EQ(actions.size(), 2u);

  const ActionRecord& a = actions[0];
  EXPECT_EQ(a.id, first.action_id);
  EXPECT_EQ(a.episode_id, 1);
  EXPECT_EQ(a.step, 0);
  EXPECT_EQ(a.action.pose.x, full.action.pose.x);
  EXPECT_EQ(a.action.pose.y, full.action.pose.y);
  EXPECT_EQ(a.action.pose.z, full.action.pose.z);
  EXPECT_EQ(a.action.pose.a, full.action.pose.a);
  EXPECT_EQ(a.action.primitive, Primitive::shift_y);
  EXPECT_EQ(a.action.bin, 1);
  EXPECT_EQ(a.outcome.reward, 0.375);
  EXPECT_TRUE(a.outcome.refused_collision);
  EXPECT_EQ(a.outcome.final_opening_m, 0.0123);
  EXPECT_EQ(a.outcome.objects_moved_to_other_bin, 2);
  EXPECT_EQ(a.outcome.objects_lost, 1);
  EXPECT_TRUE(a.outcome.physics_reset);
  EXPECT_EQ(a.outcome.robot_time_s, 4.5);
  EXPECT_EQ(a.cumulative_robot_time_s, 12.25);
  EXPECT_EQ(a.estimated_reward, 0.625);
  EXPECT_EQ(a.estimated_sigma, 0.125);
  EXPECT_EQ(a.policy, "epsilon_greedy");
  EXPECT_EQ(a.epsilon, 0.1);
  EXPECT_EQ(a.image_before_id, first.image_before_id);
  EXPECT_EQ(a.image_after_id, first.image_after_id);
  EXPECT_FALSE(a.created_at.empty());

  const ActionRecord& b = actions[1];
  EXPECT_EQ(b.id, second_id);
  EXPECT_EQ(b.step, 1);
  EXPECT_EQ(b.action.primitive, Primitive::grasp_086);
  EXPECT_FALSE(b.estimated_reward.has_value());
  EXPECT_FALSE(b.estimated_sigma.has_value());
  EXPECT_FALSE(b.epsilon.has_value());
  EXPECT_FALSE(b.outcome.refused_collision);
  EXPECT_EQ(b.image_before_id, first.image_after_id);
  EXPECT_EQ(b.image_after_id, first.image_before_id);

  EXPECT_EQ(dataset.load_image(a.image_before_id).to_u16(), before.to_u16());
  EXPECT_EQ(dataset.load_image(a.image_after_id).to_u16(), after.to_u16());
}

TEST_P(AnyEngine, SharedImagesAreStoredOnce) {
  // The after image of action t is the before image of action t + 1: n actions need n + 1 images.
  Dataset dataset = Dataset::open(location("shared"), OpenMode::create_or_open);
  const std::int64_t episode = dataset.begin_episode(make_episode_info());
  std::vector<OrthographicImage> images;
  for (std::uint32_t k = 0; k < 5; ++k) images.push_back(make_bin_image(10 + k));

  std::vector<RecordedIds> ids;
  ids.push_back(dataset.record_action(make_record(episode, 0), images[0], images[1]));
  for (int step = 1; step < 4; ++step) {
    ids.push_back(dataset.record_action(make_record(episode, step), ids.back().image_after_id,
                                        images[static_cast<std::size_t>(step) + 1]));
  }
  EXPECT_EQ(dataset.stats().images, 5);
  const std::vector<ActionRecord> actions = dataset.actions();
  ASSERT_EQ(actions.size(), 4u);
  for (std::size_t t = 0; t + 1 < actions.size(); ++t) {
    EXPECT_EQ(actions[t].image_after_id, actions[t + 1].image_before_id);
    EXPECT_EQ(actions[t].image_after_id, ids[t].image_after_id);
  }
  for (std::size_t t = 0; t < actions.size(); ++t) {
    EXPECT_EQ(dataset.load_image(actions[t].image_before_id).to_u16(), images[t].to_u16());
    EXPECT_EQ(dataset.load_image(actions[t].image_after_id).to_u16(), images[t + 1].to_u16());
  }

  // The same object on both sides (nothing changed, e.g. a physics reset) is one image too.
  const RecordedIds same = dataset.record_action(make_record(episode, 4), images[4], images[4]);
  EXPECT_EQ(same.image_before_id, same.image_after_id);
  EXPECT_EQ(dataset.stats().images, 6);
}

TEST_P(AnyEngine, ActionsFilterByEpisodeAndPrimitive) {
  Dataset dataset = Dataset::open(location("filter"), OpenMode::create_or_open);
  const std::int64_t image = dataset.store_image(make_bin_image(1));
  const std::int64_t e1 = dataset.begin_episode(make_episode_info());
  const std::int64_t e2 = dataset.begin_episode(make_episode_info());
  const auto record = [&](std::int64_t episode, int step, Primitive primitive) {
    ActionRecord r = make_record(episode, step, primitive);
    r.image_before_id = image;
    r.image_after_id = image;
    return dataset.record_action(r);
  };
  record(e1, 0, Primitive::grasp_025);
  record(e2, 0, Primitive::shift_x);
  record(e1, 1, Primitive::shift_x);
  record(e2, 1, Primitive::grasp_025);
  record(e2, 2, Primitive::shift_x);

  const auto steps = [](const std::vector<ActionRecord>& actions) {
    std::vector<std::pair<std::int64_t, int>> result;
    for (const ActionRecord& a : actions) result.emplace_back(a.episode_id, a.step);
    return result;
  };
  using Steps = std::vector<std::pair<std::int64_t, int>>;
  EXPECT_EQ(steps(dataset.actions()), (Steps{{e1, 0}, {e2, 0}, {e1, 1}, {e2, 1}, {e2, 2}}));
  EXPECT_EQ(steps(dataset.actions({.episode_id = e2})), (Steps{{e2, 0}, {e2, 1}, {e2, 2}}));
  EXPECT_EQ(steps(dataset.actions({.primitive = Primitive::shift_x})), (Steps{{e2, 0}, {e1, 1}, {e2, 2}}));
  EXPECT_EQ(steps(dataset.actions({.episode_id = e1, .primitive = Primitive::shift_x})), (Steps{{e1, 1}}));
  EXPECT_TRUE(dataset.actions({.primitive = Primitive::grasp_086}).empty());
  EXPECT_EQ(dataset.action_count(), 5);
}

TEST_P(AnyEngine, StatsCountRowsAndRewardRatesPerPrimitive) {
  const std::string file = location("stats");
  Dataset dataset = Dataset::open(file, OpenMode::create_or_open);
  const DatasetStats empty = dataset.stats();
  EXPECT_EQ(empty.actions, 0);
  for (const PrimitiveStats& p : empty.per_primitive) {
    EXPECT_EQ(p.attempts, 0);
    EXPECT_EQ(p.mean_reward, 0.0);
  }

  const std::int64_t episode = dataset.begin_episode(make_episode_info());
  dataset.begin_episode(make_episode_info());  // an episode without actions still counts
  std::int64_t last = dataset.store_image(make_bin_image(0));
  int step = 0;
  const auto record = [&](Primitive primitive, double reward, bool refused = false) {
    ActionRecord r = make_record(episode, step++, primitive, reward);
    r.outcome.refused_collision = refused;
    last = dataset.record_action(r, last, make_bin_image(static_cast<std::uint32_t>(step))).image_after_id;
  };
  // grasp_050: 3 of 4 succeed; grasp_070: 0 of 1 (refused); shift_x: mean of 0.25 and 0.75.
  record(Primitive::grasp_050, 1.0);
  record(Primitive::grasp_050, 1.0);
  record(Primitive::grasp_050, 0.0);
  record(Primitive::grasp_050, 1.0);
  record(Primitive::grasp_070, 0.0, true);
  record(Primitive::shift_x, 0.25);
  record(Primitive::shift_x, 0.75);

  const DatasetStats stats = dataset.stats();
  EXPECT_EQ(stats.episodes, 2);
  EXPECT_EQ(stats.actions, 7);
  EXPECT_EQ(stats.images, 8);
  const auto& p = stats.per_primitive;
  EXPECT_EQ(p[index_of(Primitive::grasp_050)].attempts, 4);
  EXPECT_DOUBLE_EQ(p[index_of(Primitive::grasp_050)].mean_reward, 0.75);
  EXPECT_EQ(p[index_of(Primitive::grasp_050)].refused, 0);
  EXPECT_EQ(p[index_of(Primitive::grasp_070)].attempts, 1);
  EXPECT_EQ(p[index_of(Primitive::grasp_070)].refused, 1);
  EXPECT_DOUBLE_EQ(p[index_of(Primitive::grasp_070)].mean_reward, 0.0);
  EXPECT_EQ(p[index_of(Primitive::shift_x)].attempts, 2);
  EXPECT_DOUBLE_EQ(p[index_of(Primitive::shift_x)].mean_reward, 0.5);
  for (const Primitive unused : {Primitive::grasp_025, Primitive::grasp_086, Primitive::shift_y}) {
    EXPECT_EQ(p[index_of(unused)].attempts, 0);
  }

  if (is_sqlite()) {
    // While the connection is open the data sits (partly) in the WAL; both files count.
    EXPECT_EQ(stats.database_file_bytes, fs::file_size(file));
    EXPECT_EQ(stats.wal_file_bytes, fs::exists(file + "-wal") ? fs::file_size(file + "-wal") : 0u);
  } else {
    EXPECT_EQ(stats.wal_file_bytes, 0u);
  }
  EXPECT_GT(stats.size_on_disk_bytes(), 8u * 1000u) << "eight images of some kilobytes each";
}

TEST_P(AnyEngine, ReadOnlyRefusesEveryWrite) {
  const std::string file = location("read_only");
  std::int64_t image = 0;
  {
    Dataset dataset = Dataset::open(file, OpenMode::create_or_open);
    const std::int64_t episode = dataset.begin_episode(make_episode_info());
    image = dataset.record_action(make_record(episode, 0), make_bin_image(1), make_bin_image(2)).image_after_id;
  }
  Dataset dataset = Dataset::open(file, OpenMode::read_only);
  EXPECT_TRUE(dataset.read_only());
  const OrthographicImage picture = make_bin_image(3);
  ActionRecord record = make_record(1, 1);
  record.image_before_id = image;
  record.image_after_id = image;
  for (const std::string& message : {
           runtime_error_message([&] { dataset.begin_episode(make_episode_info()); }),
           runtime_error_message([&] { dataset.store_image(picture); }),
           runtime_error_message([&] { dataset.record_action(record, image, picture); }),
           runtime_error_message([&] { dataset.record_action(record); }),
           runtime_error_message([&] { dataset.set_collection_config({{"x", 1}}); }),
       }) {
    EXPECT_NE(message.find(file), std::string::npos) << message;
    EXPECT_NE(message.find("read_only"), std::string::npos) << message;
  }
  // Reads work, and nothing was written.
  EXPECT_EQ(dataset.action_count(), 1);
  EXPECT_EQ(dataset.stats().images, 2);
  EXPECT_EQ(dataset.load_image(image).to_u16(), make_bin_image(2).to_u16());
  EXPECT_EQ(dataset.collection_config(), nlohmann::json::object());
}

TEST_F(DatasetFile, ReadOnlyOnAMissingFileNamesThePath) {
  const std::string file = path("missing.db");
  const std::string message = runtime_error_message([&] { Dataset::open(file, OpenMode::read_only); });
  EXPECT_NE(message.find(file), std::string::npos) << message;
  EXPECT_NE(message.find("no such file"), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(file)) << "read_only must not create the file";
}

TEST_F(DatasetFile, MissingDirectoryNamesThePath) {
  const std::string file = path("no/such/directory/data.db");
  const std::string message = runtime_error_message([&] { Dataset::open(file, OpenMode::create_or_open); });
  EXPECT_NE(message.find(file), std::string::npos) << message;
  EXPECT_NE(message.find("cannot open"), std::string::npos) << message;
}

TEST_F(DatasetFile, RandomBytesAreNotADatabaseAndStayUntouched) {
  const std::string file = path("random.db");
  std::vector<std::uint8_t> bytes(8192);
  std::mt19937 rng(11);
  for (std::uint8_t& b : bytes) b = static_cast<std::uint8_t>(rng());
  {
    std::ofstream out(file, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  }
  for (const OpenMode mode : {OpenMode::create_or_open, OpenMode::read_only}) {
    const std::string message = runtime_error_message([&] { Dataset::open(file, mode); });
    EXPECT_NE(message.find(file), std::string::npos) << message;
    EXPECT_NE(message.find("not a SQLite database"), std::string::npos) << message;
  }
  EXPECT_EQ(read_bytes(file), bytes);
  EXPECT_FALSE(fs::exists(file + "-wal"));
}

TEST_F(DatasetFile, ForeignSqliteDatabaseIsRefusedAndStaysUntouched) {
  const std::string file = path("foreign.db");
  exec_sql(file, "CREATE TABLE inventory (item TEXT, count INTEGER); INSERT INTO inventory VALUES ('bolt', 3);");
  const std::vector<std::uint8_t> bytes = read_bytes(file);
  for (const OpenMode mode : {OpenMode::create_or_open, OpenMode::read_only}) {
    const std::string message = runtime_error_message([&] { Dataset::open(file, mode); });
    EXPECT_NE(message.find(file), std::string::npos) << message;
    EXPECT_NE(message.find("not a pickahead dataset"), std::string::npos) << message;
    EXPECT_NE(message.find("meta"), std::string::npos) << message;
  }
  EXPECT_EQ(read_bytes(file), bytes);
  EXPECT_EQ(query_text(file, "PRAGMA journal_mode"), "delete") << "must not switch someone else's file to WAL";
}

TEST_F(DatasetFile, EmptySqliteDatabaseIsRefusedReadOnly) {
  const std::string file = path("empty.db");
  { std::ofstream touch(file); }  // a zero-byte file is an empty SQLite database
  const std::string message = runtime_error_message([&] { Dataset::open(file, OpenMode::read_only); });
  EXPECT_NE(message.find(file), std::string::npos) << message;
  EXPECT_NE(message.find("no tables"), std::string::npos) << message;
  // create_or_open turns it into a dataset.
  EXPECT_EQ(Dataset::open(file, OpenMode::create_or_open).action_count(), 0);
}

TEST_F(DatasetFile, OtherSchemaVersionIsRefused) {
  const std::string file = path("version.db");
  { Dataset::open(file, OpenMode::create_or_open); }
  exec_sql(file, "UPDATE meta SET value = '99' WHERE key = 'schema_version'");
  for (const OpenMode mode : {OpenMode::create_or_open, OpenMode::read_only}) {
    const std::string message = runtime_error_message([&] { Dataset::open(file, mode); });
    EXPECT_NE(message.find(file), std::string::npos) << message;
    EXPECT_NE(message.find("schema_version 99"), std::string::npos) << message;
  }
  exec_sql(file, "DELETE FROM meta WHERE key = 'schema_version'");
  const std::string message = runtime_error_message([&] { Dataset::open(file, OpenMode::read_only); });
  EXPECT_NE(message.find("no schema_version"), std::string::npos) << message;
}

TEST_F(DatasetFile, MissingTableIsRefused) {
  const std::string file = path("missing_table.db");
  { Dataset::open(file, OpenMode::create_or_open); }
  exec_sql(file, "DROP TABLE actions");
  const std::string message = runtime_error_message([&] { Dataset::open(file, OpenMode::create_or_open); });
  EXPECT_NE(message.find(file), std::string::npos) << message;
  EXPECT_NE(message.find("no table 'actions'"), std::string::npos) << message;
}

TEST_F(DatasetFile, UndecodableImageBlobNamesTheImageId) {
  const std::string file = path("blob.db");
  std::int64_t good = 0;
  std::int64_t bad = 0;
  {
    Dataset dataset = Dataset::open(file, OpenMode::create_or_open);
    good = dataset.store_image(make_bin_image(1));
    bad = dataset.store_image(make_bin_image(2));
  }
  ASSERT_EQ(bad, 2);
  exec_sql(file, "UPDATE images SET data = x'0011223344556677889900' WHERE id = 2");
  Dataset dataset = Dataset::open(file, OpenMode::create_or_open);
  std::string message = runtime_error_message([&] { dataset.load_image(bad); });
  EXPECT_NE(message.find("image 2"), std::string::npos) << message;
  EXPECT_NE(message.find(file), std::string::npos) << message;
  EXPECT_NE(message.find("not PNG"), std::string::npos) << message;

  // A real PNG cut short, and a PNG whose size disagrees with the row's.
  exec_sql(file, "UPDATE images SET data = substr((SELECT data FROM images WHERE id = 1), 1, 200) WHERE id = 2");
  message = runtime_error_message([&] { dataset.load_image(bad); });
  EXPECT_NE(message.find("image 2"), std::string::npos) << message;
  exec_sql(file, "UPDATE images SET width = 100 WHERE id = 1");
  message = runtime_error_message([&] { dataset.load_image(good); });
  EXPECT_NE(message.find("image 1"), std::string::npos) << message;
  EXPECT_NE(message.find("expected 100 x"), std::string::npos) << message;

  message = runtime_error_message([&] { dataset.load_image(42); });
  EXPECT_NE(message.find("image 42 does not exist"), std::string::npos) << message;
}

TEST_P(AnyEngine, FailedRecordActionWritesNothing) {
  Dataset dataset = Dataset::open(location("atomic"), OpenMode::create_or_open);
  const std::int64_t episode = dataset.begin_episode(make_episode_info());
  const OrthographicImage before = make_bin_image(1);
  const OrthographicImage after = make_bin_image(2);
  dataset.record_action(make_record(episode, 0), before, after);
  ASSERT_EQ(dataset.stats().images, 2);

  // Each fails after the new before image would have been inserted, or at the action row itself.
  std::string message = runtime_error_message([&] { dataset.record_action(make_record(episode, 1), before, 99); });
  EXPECT_NE(message.find("image 99 does not exist"), std::string::npos) << message;
  message = runtime_error_message([&] { dataset.record_action(make_record(episode + 5, 1), before, after); });
  EXPECT_NE(message.find("episode " + std::to_string(episode + 5) + " does not exist"), std::string::npos) << message;
  message = runtime_error_message([&] { dataset.record_action(make_record(episode, 0), before, after); });
  EXPECT_NE(lowercase(message).find("unique"), std::string::npos) << message;  // step 0 is taken

  const DatasetStats stats = dataset.stats();
  EXPECT_EQ(stats.actions, 1);
  EXPECT_EQ(stats.images, 2) << "the images of a failed record_action must be rolled back";
  EXPECT_EQ(dataset.integrity_check(), "ok");
  // The dataset is still usable after the failures.
  dataset.record_action(make_record(episode, 1), 2, after);
  EXPECT_EQ(dataset.action_count(), 2);
}

TEST_P(AnyEngine, RecordActionRejectsNonFiniteNumbersNamingTheField) {
  Dataset dataset = Dataset::open(location("finite"), OpenMode::create_or_open);
  const std::int64_t episode = dataset.begin_episode(make_episode_info());
  const std::int64_t image = dataset.store_image(make_bin_image(1));
  const auto message_of = [&](const ActionRecord& record) -> std::string {
    try {
      dataset.record_action(record, image, image);
    } catch (const std::invalid_argument& error) {
      return error.what();
    }
    return "";
  };
  ActionRecord r = make_record(episode, 0);
  r.action.pose.x = std::nan("");
  EXPECT_NE(message_of(r).find("action.pose.x"), std::string::npos);
  r = make_record(episode, 0);
  r.estimated_reward = std::numeric_limits<double>::infinity();
  EXPECT_NE(message_of(r).find("estimated_reward"), std::string::npos);
  r = make_record(episode, 0);
  r.epsilon = 1.5;
  EXPECT_NE(message_of(r).find("epsilon"), std::string::npos);
  r = make_record(episode, -1);
  EXPECT_NE(message_of(r).find("step"), std::string::npos);
  EXPECT_EQ(dataset.action_count(), 0);
}

TEST_F(DatasetFile, MovedDatasetKeepsWorking) {
  Dataset first = Dataset::open(path("move.db"), OpenMode::create_or_open);
  const std::int64_t episode = first.begin_episode(make_episode_info());
  Dataset second = std::move(first);
  second.record_action(make_record(episode, 0), make_bin_image(1), make_bin_image(2));
  Dataset third = Dataset::open(path("other.db"), OpenMode::create_or_open);
  third = std::move(second);
  EXPECT_EQ(third.action_count(), 1);
}

}  // namespace
}  // namespace pickahead

namespace pickahead {
namespace {

TEST_P(AnyEngine, PublishedModelsRoundTripNewestLast) {
  const std::string where = location("models");
  std::vector<std::uint8_t> first(70000), second(1000);
  std::mt19937 rng(5);
  for (auto& b : first) b = static_cast<std::uint8_t>(rng());
  for (auto& b : second) b = static_cast<std::uint8_t>(rng());
  first[0] = 0;  // bytes, not text: zeros and every other value survive
  std::int64_t first_id = 0, second_id = 0;
  {
    Dataset dataset = Dataset::open(where, OpenMode::create_or_open);
    EXPECT_FALSE(dataset.latest_model("manipulation"));
    first_id = dataset.publish_model("manipulation", 500, {{"loss", 0.25}}, first);
    dataset.publish_model("transition", 0, {}, second);
    second_id = dataset.publish_model("manipulation", 1000, {{"loss", 0.2}}, second);
    EXPECT_THROW(dataset.publish_model("", 0, {}, second), std::invalid_argument);
    EXPECT_THROW(dataset.publish_model("manipulation", -1, {}, second), std::invalid_argument);
  }
  Dataset dataset = Dataset::open(where, OpenMode::read_only);
  const std::optional<PublishedModel> latest = dataset.latest_model("manipulation");
  ASSERT_TRUE(latest);
  EXPECT_EQ(latest->id, second_id);
  EXPECT_GT(second_id, first_id);
  EXPECT_EQ(latest->trained_on_actions, 1000);
  EXPECT_EQ(latest->metadata, (nlohmann::json{{"loss", 0.2}}));
  EXPECT_FALSE(latest->created_at.empty());
  EXPECT_EQ(dataset.model_bytes(first_id), first);
  EXPECT_EQ(dataset.model_bytes(second_id), second);
  EXPECT_EQ(dataset.published_models().size(), 3u);
  EXPECT_FALSE(dataset.latest_model("planner"));
  const std::string message = runtime_error_message([&] { dataset.model_bytes(9999); });
  EXPECT_NE(message.find("model 9999 does not exist"), std::string::npos) << message;
  EXPECT_NE(runtime_error_message([&] { dataset.publish_model("manipulation", 1, {}, second); }).find("read_only"),
            std::string::npos);
}

TEST_F(DatasetFile, VersionOneIsMigratedWhenOpenedForWritingAndReadAsItIsOtherwise) {
  const std::string file = path("version_one.db");
  {
    Dataset dataset = Dataset::open(file, OpenMode::create_or_open);
    dataset.record_action(make_record(dataset.begin_episode(make_episode_info()), 0), make_bin_image(1),
                          make_bin_image(2));
  }
  // What a build before the models table wrote.
  exec_sql(file, "DROP TABLE models; UPDATE meta SET value = '1' WHERE key = 'schema_version'");
  {
    const Dataset dataset = Dataset::open(file, OpenMode::read_only);
    EXPECT_EQ(dataset.meta_value("schema_version"), "1");
    EXPECT_FALSE(dataset.latest_model("manipulation"));
    EXPECT_TRUE(dataset.published_models().empty());
    EXPECT_EQ(dataset.action_count(), 1);
  }
  EXPECT_EQ(query_text(file, "SELECT count(*) FROM sqlite_master WHERE name = 'models'"), "0") << "read_only wrote";
  Dataset dataset = Dataset::open(file, OpenMode::create_or_open);
  EXPECT_EQ(dataset.meta_value("schema_version"), std::to_string(dataset_schema_version));
  const std::vector<std::uint8_t> bytes = {1, 2, 3};
  dataset.publish_model("manipulation", 1, {}, bytes);
  EXPECT_EQ(dataset.model_bytes(dataset.latest_model("manipulation")->id), bytes);
  EXPECT_EQ(dataset.action_count(), 1);
  EXPECT_EQ(dataset.integrity_check(), "ok");
}

TEST(DatasetLocation, ChoosesTheEngineByTheValue) {
  EXPECT_EQ(DatasetLocation::parse("data/a.db").engine, DatasetEngine::sqlite);
  EXPECT_EQ(DatasetLocation::parse("data/a.db").target, "data/a.db");
  EXPECT_EQ(DatasetLocation::parse("sqlite:/tmp/b.db").target, "/tmp/b.db");
  EXPECT_EQ(DatasetLocation::parse("sqlite:/tmp/b.db").engine, DatasetEngine::sqlite);
  for (const std::string uri : {"postgresql://robot@db.lab:5433/bins", "postgres://db.lab/bins"}) {
    const DatasetLocation location = DatasetLocation::parse(uri);
    EXPECT_EQ(location.engine, DatasetEngine::postgresql) << uri;
    EXPECT_EQ(location.target, uri);
    EXPECT_EQ(location.display, uri);
  }
  EXPECT_THROW(DatasetLocation::parse(""), std::invalid_argument);
  EXPECT_THROW(DatasetLocation::parse("sqlite:"), std::invalid_argument);
}

TEST(DatasetLocation, PasswordsAreTakenOutOfWhatIsShown) {
  const std::pair<std::string, std::string> cases[] = {
      {"postgresql://robot:s3cret@db.lab:5432/bins", "postgresql://robot@db.lab:5432/bins"},
      {"postgresql://robot:s3cret@db.lab/bins?sslmode=require&password=s3cret&connect_timeout=5",
       "postgresql://robot@db.lab/bins?sslmode=require&connect_timeout=5"},
      {"postgres://db.lab/bins?password=s3cret", "postgres://db.lab/bins"},
      {"postgresql://robot@db.lab/bins", "postgresql://robot@db.lab/bins"},
      {"data/with:colon@at.db", "data/with:colon@at.db"},
  };
  for (const auto& [value, shown] : cases) {
    EXPECT_EQ(redact_dataset_location(value), shown) << value;
    EXPECT_EQ(DatasetLocation::parse(value).display, shown) << value;
    EXPECT_EQ(DatasetLocation::parse(value).target, value.rfind("sqlite:", 0) == 0 ? value.substr(7) : value);
  }
}

TEST(DatasetLocation, NoServerIsAnErrorNamingTheUriWithoutItsPassword) {
  // Port 1 on the loopback: nothing listens there, so the connection is refused at once.
  const std::string message = runtime_error_message(
      [] { Dataset::open("postgresql://robot:s3cret@127.0.0.1:1/bins?connect_timeout=2", OpenMode::read_only); });
  EXPECT_NE(message.find("postgresql://robot@127.0.0.1:1/bins?connect_timeout=2"), std::string::npos) << message;
  EXPECT_NE(message.find("cannot connect"), std::string::npos) << message;
  EXPECT_EQ(message.find("s3cret"), std::string::npos) << message;
}

}  // namespace
}  // namespace pickahead
