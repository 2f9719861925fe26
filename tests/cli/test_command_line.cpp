// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The command-line grammar: modifiers, error marking, frame wildcards, help.
#include <sstream>

#include <catch2/catch.hpp>

#include "cli/command_line.h"
#include "cli/commands.h"
#include "common/echo.h"
#include "common/frames.h"
#include "common/spelling.h"

using namespace gk;
using namespace gk::cli;

TEST_CASE("a command token splits into its name and name=value modifiers",
          "[command_line]")
{
    CommandToken t;
    std::string error;
    REQUIRE(parse_command_token("--denoise:filter=bilateral:sigma_d=3", t, error));
    CHECK(t.name == "--denoise");
    CHECK(t.modifiers.size() == 2);
    CHECK(t.modifiers["filter"] == "bilateral");
    CHECK(t.modifiers["sigma_d"] == "3");
}

TEST_CASE("a modifier value may contain colons that do not start a modifier",
          "[command_line]")
{
    CommandToken t;
    std::string error;
    REQUIRE(parse_command_token("--rmslab:out=C:/x/err.exr:layer=indirect", t, error));
    CHECK(t.modifiers["out"] == "C:/x/err.exr");
    CHECK(t.modifiers["layer"] == "indirect");
}

TEST_CASE("a modifier without '=' or given twice is an error", "[command_line]")
{
    CommandToken t;
    std::string error;
    CHECK_FALSE(parse_command_token("--denoise:bilateral", t, error));
    CHECK_THAT(error, Catch::Contains("name=value"));
    CHECK_FALSE(parse_command_token("--denoise:radius=2:radius=3", t, error));
    CHECK_THAT(error, Catch::Contains("twice"));
}

TEST_CASE("negative numbers and '-' are not commands", "[command_line]")
{
    CHECK(is_command("-o"));
    CHECK(is_command("--add"));
    CHECK_FALSE(is_command("-1.5"));
    CHECK_FALSE(is_command("-"));
    CHECK_FALSE(is_command("in.exr"));
}

TEST_CASE("the error marker sits under the failing token", "[command_line]")
{
    std::string marked = mark_token({"gkdenoise", "in.exr", "--bogus", "-o", "x.exr"}, 2);
    auto newline       = marked.find('\n');
    std::string line = marked.substr(0, newline), carets = marked.substr(newline + 1);
    CHECK(carets.find('^') == line.find("--bogus"));
    CHECK(carets.size() - carets.find('^') == std::string("--bogus").size());
}

TEST_CASE("'#' is four digits and each '@' one digit, as in oiiotool", "[command_line]")
{
    CHECK(substitute_frame("shot.#.exr", 7) == "shot.0007.exr");
    CHECK(substitute_frame("shot.@@.exr", 7) == "shot.07.exr");
    CHECK(substitute_frame("plain.exr", 7) == "plain.exr");
    std::vector<int> frames;
    std::string error;
    REQUIRE(parse_frames("1-5x2", frames, error));
    CHECK(frames == std::vector<int>{1, 3, 5});
    CHECK_FALSE(parse_frames("one-ten", frames, error));
}

TEST_CASE("a run of '#' is one digit each, as Blender writes frame names",
          "[command_line]")
{
    CHECK(substitute_frame("shot_####.exr", 7) == "shot_0007.exr");
    CHECK(substitute_frame("shot_##.exr", 7) == "shot_07.exr");
    CHECK(substitute_frame("shot.#.exr", 12) == "shot.0012.exr");
    // A '%' of the name is the name's, not a printf directive (found by fuzzing).
    CHECK(substitute_frame("shot_%0$d.#.exr", 7) == "shot_%0$d.0007.exr");
}

TEST_CASE("a frame range is refused, not expanded, above the frame limit",
          "[command_line]")
{
    std::vector<int> frames;
    std::string error;
    CHECK_FALSE(parse_frames("1-100000000", frames, error));
    CHECK_THAT(error, Catch::Contains("100000000 frames") && Catch::Contains("at most"));
    CHECK(frames.empty());
    REQUIRE(parse_frames("1-1000000", frames, error));
    CHECK(frames.size() == 1000000);
}

namespace {

/// `text` with every run of blanks and line breaks made one space, so that
/// wrapped help reads as the table's one-line text.
std::string unwrapped(const std::string& text)
{
    std::string out;
    for (char c : text) {
        const bool blank = c == ' ' || c == '\n';
        if (blank && (out.empty() || out.back() == ' ')) continue;
        out += blank ? ' ' : c;
    }
    return out;
}

} // namespace

TEST_CASE("--help names every command of the table with its help line", "[command_line]")
{
    const std::string help = unwrapped(help_text());
    for (const CommandSpec& command : command_table()) {
        INFO(command.name);
        CHECK_THAT(help, Catch::Contains(command.name) &&
                             Catch::Contains(unwrapped(command.help)));
    }
    CHECK_THAT(help,
               Catch::Contains("left to right") && Catch::Contains("--cmd:name=value"));
}

TEST_CASE("--help fits 80 columns", "[command_line]")
{
    std::istringstream lines(help_text());
    std::string line;
    int number = 0;
    while (std::getline(lines, line)) {
        ++number;
        INFO("line " << number << ": " << line);
        CHECK(line.size() <= 80);
    }
    CHECK(number > 50); // the whole text was read
}

TEST_CASE("a long user string is echoed cut, at a UTF-8 character boundary",
          "[command_line]")
{
    REQUIRE(gk::echoed("density") == "density");
    REQUIRE(gk::echoed(std::string(300, 'g'), 256) ==
            std::string(256, 'g') + "... (300 bytes in all)");
    // "é" is two bytes; a cut between them would leave half a character.
    std::string accents;
    for (int i = 0; i < 200; ++i)
        accents += "\xc3\xa9";
    const std::string cut = gk::echoed(accents, 255);
    REQUIRE(cut.substr(0, 254) == accents.substr(0, 254));
    REQUIRE(cut.substr(254) == "... (400 bytes in all)");
    // A word of a megabyte gets no spelling hint (and takes no time).
    REQUIRE(gk::closest_spelling(std::string(1 << 20, 'g'), {"grid"}).empty());
}
