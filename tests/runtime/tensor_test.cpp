// Tensor views: shapes, strides, broadcasting and bounds, on the cpu backend
// (views are backend independent).
#include "support/backends.hpp"

namespace umwelt::test {
namespace {

Context& cpu() {
  static Context c([] {
    ContextOptions o;
    o.backend = "cpu";
    return o;
  }());
  return c;
}

TEST(Tensor, ContiguousStridesAndNumel) {
  Tensor t = cpu().tensor(DType::f32, {2, 3, 4});
  EXPECT_EQ(t.strides(), (std::vector<std::size_t>{12, 4, 1}));
  EXPECT_EQ(t.numel(), 24u);
  EXPECT_TRUE(t.is_contiguous());
  EXPECT_FALSE(t.permute({0, 2, 1}).is_contiguous());
  EXPECT_TRUE(t.reshape({6, 4}).is_contiguous());
  EXPECT_THROW(t.reshape({5, 5}), Error);
  EXPECT_THROW(t.permute({0, 2, 1}).reshape({24}), Error);
  EXPECT_THROW(t.permute({0, 0, 1}), Error);
}

TEST(Tensor, SliceMovesTheOffset) {
  Tensor t = cpu().tensor(DType::f32, {4, 5});
  Tensor s = t.slice(1, 2, 4);
  EXPECT_EQ(s.shape(), (Shape{4, 2}));
  EXPECT_EQ(s.offset(), 2u);
  EXPECT_FALSE(s.is_contiguous());
  EXPECT_THROW(t.slice(1, 3, 6), Error);
  EXPECT_THROW(t.slice(2, 0, 1), Error);
}

TEST(Tensor, BroadcastRules) {
  EXPECT_EQ(broadcast_shapes({3, 1}, {1, 5}), (Shape{3, 5}));
  EXPECT_EQ(broadcast_shapes({2, 3, 4}, {4}), (Shape{2, 3, 4}));
  EXPECT_EQ(broadcast_shapes({}, {7}), (Shape{7}));
  EXPECT_EQ(broadcast_shapes({0, 1}, {1, 3}), (Shape{0, 3}));
  EXPECT_THROW(broadcast_shapes({3}, {4}), Error);
  Tensor row = cpu().tensor(DType::f32, {5});
  Tensor b = row.broadcast_to({3, 5});
  EXPECT_EQ(b.strides(), (std::vector<std::size_t>{0, 1}));
  EXPECT_THROW(row.broadcast_to({5, 3}), Error);
  EXPECT_THROW(row.broadcast_to({}), Error);
}

TEST(Tensor, ViewsOutsideTheirBufferAreRejected) {
  Buffer b = cpu().alloc(40);  // 10 elements
  EXPECT_NO_THROW(Tensor(b, DType::f32, {10}));
  EXPECT_NO_THROW(Tensor(b, DType::f32, {5}, 5));
  EXPECT_THROW(Tensor(b, DType::f32, {5}, 6), Error);
  EXPECT_THROW(Tensor(b, DType::f32, {3, 4}), Error);
  EXPECT_NO_THROW(Tensor(b, DType::f32, {2, 2}, {8, 1}, 0));  // last element 9
  EXPECT_THROW(Tensor(b, DType::f32, {2, 2}, {9, 1}, 0), Error);
  EXPECT_THROW(Tensor(b, DType::f32, {2, 2}, {1}, 0), Error);
  EXPECT_NO_THROW(Tensor(b, DType::f32, {0, 100}));  // empty views touch nothing
}

TEST(Tensor, AbsurdShapesAreErrorsNotOverflows) {
  const std::size_t huge = std::size_t(1) << 40;
  EXPECT_THROW(checked_numel({huge, huge}), Error);
  EXPECT_THROW(cpu().tensor(DType::f32, {huge, huge}), Error);
  EXPECT_THROW(cpu().tensor(DType::f32, {std::size_t(1) << 62}), Error);  // 2^64 bytes
  try {
    cpu().tensor(DType::f32, {huge});  // representable, but no device has 4 TiB
    ADD_FAILURE() << "a 4 TiB tensor was allocated";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::out_of_memory) << e.what();
  }
  Buffer b = cpu().alloc(16);
  EXPECT_THROW(Tensor(b, DType::f32, {2, 2}, {std::size_t(-1) / 2, 1}, 0), Error);
}

TEST(Tensor, TransfersCheckSizeAndLayout) {
  Tensor t = cpu().tensor(DType::f32, {2, 3});
  EXPECT_THROW(t.upload(std::vector<float>(5)), Error);
  EXPECT_THROW(t.upload(std::vector<double>(6)), Error);
  EXPECT_THROW(t.permute({1, 0}).download<float>(), Error);
  t.upload(std::vector<float>{1, 2, 3, 4, 5, 6});
  EXPECT_EQ(t.slice(0, 1, 2).download<float>(), (std::vector<float>{4, 5, 6}));
}

}  // namespace
}  // namespace umwelt::test
