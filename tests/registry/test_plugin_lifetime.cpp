// How long a plugin's code stays in the process: from its first load to the
// process's exit (RTLD_NODELETE), whatever registries come and go.
#include <dlfcn.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "mspipe/runtime/registry.hpp"

namespace fs = std::filesystem;

namespace {

const fs::path kTestingPlugin = fs::path(MSPIPE_TEST_PLUGIN_ROOT) / "testing" / "mspipe_testing.so";

bool is_mapped(const fs::path& file) {
  void* handle = ::dlopen(file.c_str(), RTLD_NOW | RTLD_NOLOAD);
  if (handle == nullptr) return false;
  ::dlclose(handle);  // drops only the reference RTLD_NOLOAD just took
  return true;
}

}  // namespace

TEST(PluginLifetime, StaysMappedAfterItsRegistryIsGoneAndLoadsAgain) {
  const fs::path file = fs::canonical(kTestingPlugin);
  ASSERT_FALSE(is_mapped(file)) << "nothing in this test binary links " << file;
  {
    mspipe::Registry registry;
    registry.load_file(file);
    ASSERT_NE(registry.find("test.counter"), nullptr);
    EXPECT_TRUE(is_mapped(file));
  }
  // Unmapping would strand the singletons of the code it pulled in.
  EXPECT_TRUE(is_mapped(file));

  // A second registry finds the same plugin, its stage types registered anew.
  mspipe::Registry again;
  again.load_file(file);
  ASSERT_EQ(again.plugins().size(), 1u);
  EXPECT_EQ(again.plugins()[0].name, "testing");
  const mspipe::StageType* counter = again.find("test.counter");
  ASSERT_NE(counter, nullptr);
  EXPECT_NE(again.create(*counter), nullptr);
}
