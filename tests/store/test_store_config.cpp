// The `store:` section: defaults, values, and misspelt keys refused.
#include <gtest/gtest.h>

#include <fstream>

#include "test_support.hpp"
#include "wiln/core/error.hpp"
#include "wiln/store/store_config.hpp"

using namespace wiln;

TEST(StoreConfig, DefaultsAndValues) {
  const store::StoreOptions d = store::read_store_config(config::Section(YAML::Node(), "store"));
  EXPECT_EQ(d.compression_level, 1);
  EXPECT_TRUE(d.synchronous_full);
  EXPECT_EQ(d.busy_timeout, 10.0);
  const auto doc = config::Document::from_string("store: {compression_level: 1, synchronous: normal, busy_timeout: 2.5}");
  const store::StoreOptions o = store::read_store_config(doc.section("store"));
  EXPECT_EQ(o.compression_level, 1);
  EXPECT_FALSE(o.synchronous_full);
  EXPECT_EQ(o.busy_timeout, 2.5);
}

TEST(StoreConfig, TheShippedPartMatchesTheDefaults) {
  const auto part = wiln::test::source_dir() / "config" / "wiln.yaml";
  ASSERT_TRUE(std::filesystem::exists(part)) << part;
  const auto doc = config::Document::load(part.string());
  const store::StoreOptions o = store::read_store_config(doc.section("store"));
  const store::StoreOptions d;
  EXPECT_EQ(o.compression_level, d.compression_level);
  EXPECT_EQ(o.synchronous_full, d.synchronous_full);
  EXPECT_EQ(o.busy_timeout, d.busy_timeout);
}

TEST(StoreConfig, BadKeysAndValuesAreNamed) {
  for (const auto& [yaml, expect] : std::vector<std::pair<std::string, std::string>>{
           {"store: {compresion_level: 3}", "compresion_level"},
           {"store: {compression_level: 11}", "compression_level"},
           {"store: {synchronous: off}", "synchronous"},
           {"store: {busy_timeout: -1}", "busy_timeout"}}) {
    try {
      store::read_store_config(config::Document::from_string(yaml).section("store"));
      ADD_FAILURE() << yaml << " accepted";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(expect), std::string::npos) << e.what();
    }
  }
}
