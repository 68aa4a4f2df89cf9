// The HDF5 layer's RAII wrappers (sweep/io/h5.hpp): datasets of every element type and
// attributes round trip, errors name the file and the object, no identifier is left open.
#include <doctest/doctest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "sweep/io/h5.hpp"

#include "results_helpers.hpp"

using namespace vibroshear;
namespace fs = std::filesystem;
using namespace vibroshear::testing::results_tests;

TEST_CASE("h5: datasets of every element type round trip") {
    const fs::path path = scratch("dtypes.h5");
    const std::vector<double> d = {1.5, -0.0, std::numeric_limits<double>::quiet_NaN(), 1e-300};
    const std::vector<double> m = {1, 2, 3, 4, 5, 6};
    const std::vector<std::int64_t> i64 = {std::numeric_limits<std::int64_t>::min(), -1, 0, 42};
    const std::vector<std::uint64_t> u64 = {std::numeric_limits<std::uint64_t>::max(), 0, 7};
    const std::vector<std::int8_t> i8 = {-128, -1, 0, 127};
    const std::vector<std::uint8_t> u8 = {0, 200, 255};
    const std::vector<std::string> text = {"ok", "", "µ, \"quoted\"", "a longer string"};
    const h5::EnumType colours{{{"red", 0}, {"green", 1}, {"blue", 2}}};
    const std::vector<std::int8_t> e = {2, 0, 1, 2};
    {
        h5::File f = h5::File::create(path);
        h5::Group g = f.create_group("g");
        g.write<double>("d", d);
        g.write<double>("m", m, {2, 3});
        g.write<std::int64_t>("i64", i64, {2, 2});
        g.write<std::uint64_t>("u64", u64);
        g.write<std::int8_t>("i8", i8);
        g.write<std::uint8_t>("u8", u8);
        g.write<double>("empty", std::vector<double>{});
        g.write_strings("vlen", text, h5::StringLayout::variable);
        g.write_strings("fixed", text, h5::StringLayout::fixed);
        g.write_enum("enum", e, colours);
        CHECK_THROWS_WITH(g.write_enum("bad", std::vector<std::int8_t>{3}, colours),
                          doctest::Contains("is not a value of its enum"));
        CHECK_THROWS_WITH(g.write<double>("shape", m, {4, 2}), doctest::Contains("shape does not match"));
    }
    h5::File f = h5::File::open_read(path);
    h5::Group g = f.open_group("g");
    const auto rd = g.open_dataset("d").read<double>();
    REQUIRE(rd.size() == d.size());
    for (std::size_t k = 0; k < d.size(); ++k) CHECK(same_bits(rd[k], d[k]));
    CHECK(g.open_dataset("m").dims() == std::vector<hsize_t>{2, 3});
    CHECK(g.open_dataset("m").read<double>() == m);
    CHECK(g.open_dataset("i64").read<std::int64_t>() == i64);
    CHECK(g.open_dataset("i64").dims() == std::vector<hsize_t>{2, 2});
    CHECK(g.open_dataset("u64").read<std::uint64_t>() == u64);
    CHECK(g.open_dataset("u64").is_unsigned());
    CHECK(g.open_dataset("i8").read<std::int8_t>() == i8);
    CHECK(g.open_dataset("u8").read<std::uint8_t>() == u8);
    CHECK(g.open_dataset("empty").read<double>().empty());
    CHECK(g.open_dataset("vlen").read_strings() == text);
    CHECK(g.open_dataset("vlen").is_variable_string());
    CHECK(g.open_dataset("fixed").read_strings() == text);
    CHECK_FALSE(g.open_dataset("fixed").is_variable_string());
    h5::Dataset en = g.open_dataset("enum");
    CHECK(en.type_class() == H5T_ENUM);
    CHECK(en.read_enum() == std::vector<std::int64_t>{2, 0, 1, 2});
    CHECK(en.enum_type().members == colours.members);
    CHECK(g.members() == std::vector<std::string>{"d", "m", "i64", "u64", "i8", "u8", "empty", "vlen", "fixed", "enum"});
    CHECK(g.is_dataset("d"));
    CHECK_FALSE(f.is_dataset("g"));
    CHECK(f.is_group("g"));
    CHECK_THROWS_WITH(g.open_dataset("vlen").read<double>(), doctest::Contains("not a numeric dataset"));
}

TEST_CASE("h5: attributes round trip and replace") {
    const fs::path path = scratch("attributes.h5");
    const std::vector<std::int8_t> flags = {0, 1, 2};
    const std::vector<double> values = {0.5, -2.0};
    {
        h5::File f = h5::File::create(path);
        f.write_attribute("x", 0.1);
        f.write_attribute("n", std::int64_t{-5});
        f.write_attribute("id", std::numeric_limits<std::uint64_t>::max());
        f.write_attribute("s", "d = rho_p = V = 1, µ");
        f.write_attribute("empty", "");
        f.write_attribute("flags", std::span<const std::int8_t>(flags));
        f.write_attribute("values", std::span<const double>(values));
        f.write_attribute("n", std::int64_t{9});  // replaces
        h5::Dataset ds = f.write<double>("d", values);
        ds.write_attribute("units", "d/V");
    }
    h5::File f = h5::File::open_read(path);
    CHECK(same_bits(f.attribute<double>("x"), 0.1));
    CHECK(f.attribute<std::int64_t>("n") == 9);
    CHECK(f.attribute<double>("n") == 9.0);
    CHECK(f.attribute<std::uint64_t>("id") == std::numeric_limits<std::uint64_t>::max());
    CHECK(f.string_attribute("s") == "d = rho_p = V = 1, µ");
    CHECK(f.string_attribute("empty").empty());
    CHECK(f.open_attribute("flags").read<std::int8_t>() == flags);
    CHECK(f.open_attribute("values").read<double>() == values);
    CHECK(f.open_dataset("d").string_attribute("units") == "d/V");
    CHECK(f.attribute_names() == std::vector<std::string>{"empty", "flags", "id", "n", "s", "values", "x"});
    CHECK_THROWS_WITH(f.attribute<double>("values"), doctest::Contains("not a single value"));
    CHECK_THROWS_WITH(f.attribute<double>("missing"), doctest::Contains("attributes.h5:/@missing"));
    CHECK_THROWS_WITH(f.open_dataset("d").string_attribute("nope"), doctest::Contains("attributes.h5:/d@nope"));
}

TEST_CASE("h5: errors name the file and the object") {
    const fs::path missing = scratch("does_not_exist.h5");
    CHECK_THROWS_WITH(h5::File::open_read(missing), doctest::Contains(missing.string().c_str()));
    const fs::path text = scratch("not_hdf5.h5");
    std::ofstream(text) << "plain text\n";
    CHECK_THROWS_WITH(h5::File::open_read(text), doctest::Contains("not_hdf5.h5: not an HDF5 file"));
    CHECK_THROWS_WITH(h5::File::create(fs::path("/nonexistent-dir/x.h5")), doctest::Contains("/nonexistent-dir/x.h5"));
    const fs::path path = scratch("errors.h5");
    h5::File f = h5::File::create(path);
    h5::Group g = f.create_group("jobs");
    g.write<double>("mu", std::vector<double>{1.0});
    CHECK_THROWS_WITH(g.open_dataset("nu"), doctest::Contains("errors.h5:/jobs/nu"));
    CHECK_THROWS_WITH(f.open_group("nothing"), doctest::Contains("errors.h5:/nothing"));
    CHECK_THROWS_WITH(g.write<double>("mu", std::vector<double>{2.0}), doctest::Contains("errors.h5:/jobs/mu"));
}

TEST_CASE("h5: no identifier is left open, also after an exception") {
    REQUIRE(h5::open_object_count() == 0);
    const fs::path path = scratch("leak.h5");
    {
        h5::File f = h5::File::create(path);
        h5::Group g = f.create_group("g");
        h5::Dataset d = g.write<double>("x", std::vector<double>{1, 2});
        d.make_scale("x");
        h5::Dataset y = g.write<double>("y", std::vector<double>{3, 4});
        y.attach_scale(d, 0);
        g.write_attribute("a", "text");
        CHECK(h5::open_object_count() > 0);
        CHECK_THROWS(g.open_dataset("z"));
        CHECK_THROWS(g.write<double>("x", std::vector<double>{1}));
    }
    CHECK(h5::open_object_count() == 0);
    {
        h5::File f = h5::File::open_read(path);
        h5::Group g = f.open_group("g");
        (void)g.open_dataset("y").read<double>();
        (void)g.string_attribute("a");
        CHECK(g.open_dataset("y").is_attached(g.open_dataset("x"), 0));
        CHECK(g.open_dataset("x").is_scale());
        CHECK_THROWS(g.attribute<double>("a"));
    }
    CHECK(h5::open_object_count() == 0);
    {
        h5::Handle a(H5Screate(H5S_SCALAR), H5Sclose);
        h5::Handle b = std::move(a);
        CHECK_FALSE(a.valid());
        CHECK(b.valid());
        CHECK(H5Iis_valid(b.get()) > 0);
    }
}
