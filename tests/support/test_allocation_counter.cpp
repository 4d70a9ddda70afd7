// The allocation guard itself (allocation_counter.hpp): it sees a malloc, a calloc, a realloc and
// an aligned allocation however they are made, and one made inside a shared library (MuJoCo), so
// that a real-time test that counts 0 means the call allocated nothing.
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <memory>
#include <vector>

#include <mujoco/mujoco.h>

#include "support/allocation_counter.hpp"

namespace {

using ulna::test::AllocationScope;

// through a volatile pointer, so that the compiler cannot elide the allocation it cannot see
void* (*volatile g_malloc)(std::size_t) = std::malloc;
void* (*volatile g_calloc)(std::size_t, std::size_t) = std::calloc;
void* (*volatile g_realloc)(void*, std::size_t) = std::realloc;
void* (*volatile g_aligned_alloc)(std::size_t, std::size_t) = std::aligned_alloc;

TEST(AllocationGuard, CountsOperatorNewAndAContainersGrowth) {
  AllocationScope s;
  auto p = std::make_unique<int>(3);
  std::vector<double> v;
  v.push_back(1.0);
  EXPECT_EQ(s.count(), 2);
}

TEST(AllocationGuard, CountsMallocCallocReallocAndAlignedAllocations) {
  if (!ulna::test::malloc_hooked()) GTEST_SKIP() << "a sanitizer owns malloc in this build: operator new alone is counted";
  AllocationScope s;
  void* a = g_malloc(24);
  void* b = g_calloc(4, 8);
  a = g_realloc(a, 4096);
  void* c = nullptr;
  ASSERT_EQ(posix_memalign(&c, 64, 128), 0);
  void* d = g_aligned_alloc(64, 128);
  EXPECT_EQ(s.count(), 5);
  std::free(a);
  std::free(b);
  std::free(c);
  std::free(d);
}

TEST(AllocationGuard, CountsAnAllocationInsideASharedLibrary) {
  if (!ulna::test::malloc_hooked()) GTEST_SKIP() << "a sanitizer owns malloc in this build: operator new alone is counted";
  // MuJoCo (libmujoco.so) allocates with malloc; none of its calls goes through operator new
  const char* xml = "<mujoco><worldbody><body><joint/><geom size='0.1'/></body></worldbody></mujoco>";
  char error[256] = "";
  mjVFS vfs;
  mj_defaultVFS(&vfs);
  ASSERT_EQ(mj_makeEmptyFileVFS(&vfs, "m.xml", static_cast<int>(std::strlen(xml))), 0);
  std::memcpy(vfs.filedata[vfs.nfile - 1], xml, std::strlen(xml));
  mjModel* m = mj_loadXML("m.xml", &vfs, error, sizeof error);
  ASSERT_NE(m, nullptr) << error;
  long made = 0;
  {
    AllocationScope s;
    mjData* d = mj_makeData(m);
    made = s.count();
    mj_deleteData(d);
  }
  EXPECT_GT(made, 0) << "mj_makeData's malloc inside libmujoco is seen";
  AllocationScope step;
  mjData* d = mj_makeData(m);
  const long after_make = step.count();
  mj_step(m, d);
  EXPECT_EQ(step.count(), after_make) << "mj_step allocates nothing (its arena is mjData's)";
  mj_deleteData(d);
  mj_deleteModel(m);
  mj_deleteVFS(&vfs);
}

TEST(AllocationGuard, ThreadCountsAreThisThreadsOnly) {
  const long before = ulna::test::thread_allocations();
  auto p = std::make_unique<double>(1.0);
  EXPECT_EQ(ulna::test::thread_allocations() - before, 1);
}

}  // namespace
