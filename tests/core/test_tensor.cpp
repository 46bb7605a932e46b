#include <doctest/doctest.h>

#include <cstdint>

#include "roft/core/tensor.hpp"

using roft::Tensor;

TEST_SUITE("core") {
  TEST_CASE("tensor: CHW layout, zero fill, 64-byte alignment, matrix view") {
    Tensor t(2, 3, 4);
    CHECK(t.size() == 24);
    CHECK(t.plane() == 12);
    CHECK(reinterpret_cast<std::uintptr_t>(t.data()) % 64 == 0);
    for (std::size_t i = 0; i < t.size(); ++i) CHECK(t.data()[i] == 0.0f);
    t(1, 2, 3) = 5.0f;
    CHECK(t.data()[(1 * 3 + 2) * 4 + 3] == 5.0f);
    CHECK(t.matrix().rows() == 2);
    CHECK(t.matrix().cols() == 12);
    CHECK(t.matrix()(1, 11) == 5.0f);
    CHECK(t.channel(1)[11] == 5.0f);
    CHECK(t.shape_string() == "[2, 3, 4]");
  }

  TEST_CASE("tensor: ensure keeps contents for the same shape, resets otherwise") {
    Tensor t(1, 2, 2);
    t(0, 1, 1) = 3.0f;
    t.ensure(1, 2, 2);
    CHECK(t(0, 1, 1) == 3.0f);
    t.ensure(2, 2, 2);
    CHECK(t(0, 1, 1) == 0.0f);
    CHECK(t.size() == 8);
  }

  TEST_CASE("tensor: negative shapes are rejected") { CHECK_THROWS_AS(Tensor(-1, 2, 2), roft::Error); }
}
