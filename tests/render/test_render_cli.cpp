// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// gkrender's command line and frame plan (src/render_cli), below its main.
#include <catch2/catch.hpp>

#include <OpenImageIO/strutil.h>

#include "render/procedural_scenes.h"
#include "render_cli/command_line.h"
#include "render_cli/frame_plan.h"

using namespace gk;
using namespace gk::render_cli;
using Catch::Contains;

namespace {

Options parse(const std::vector<std::string>& args)
{
    bool help = false;
    Options o = parse_command_line(args, help);
    REQUIRE_FALSE(help);
    return o;
}

std::string refusal(const std::vector<std::string>& args)
{
    try {
        parse(args);
    } catch (const CommandLineError& e) {
        return e.what();
    }
    return "(accepted)";
}

} // namespace

TEST_CASE("the command line fills the options its flags name", "[render_cli]")
{
    const Options o = parse({"--scene", "smoke", "--res", "64x32", "--spp", "8", "--seed",
                             "7", "--attrib", "studio:job", "42", "--attrib",
                             "studio:shot", "sq010", "-q", "-o", "out.exr"});
    CHECK(o.scene == "smoke");
    CHECK(o.width == 64);
    CHECK(o.height == 32);
    CHECK(o.spp == 8);
    CHECK(o.seed == 7);
    CHECK(o.quiet);
    CHECK(o.output == "out.exr");
    CHECK(o.attributes == std::map<std::string, std::string>{{"studio:job", "42"},
                                                             {"studio:shot", "sq010"}});
}

TEST_CASE("a bad command line is refused with the flag and a hint", "[render_cli]")
{
    CHECK_THAT(refusal({"--sp", "4", "-o", "a.exr"}),
               Contains("unknown option '--sp'") && Contains("did you mean '--spp'"));
    CHECK_THAT(refusal({"-o", "a.exr", "--spp"}), Contains("--spp needs a value"));
    CHECK_THAT(refusal({"-o", "a.exr", "--join-halves", "a.gkhalf"}),
               Contains("--join-halves needs a value"));
    CHECK_THAT(refusal({"cloud", "-o", "a.exr"}),
               Contains("unexpected argument 'cloud'") && Contains("only options"));
    CHECK_THAT(refusal({"--spp", "0", "-o", "a.exr"}),
               Contains("--spp expects an integer"));
    CHECK_THAT(refusal({"--res", "64", "-o", "a.exr"}), Contains("--res expects WxH"));
    CHECK_THAT(refusal({"--scene", "cloud"}), Contains("no output"));
    CHECK_THAT(refusal({"--sample-half", "a", "-o", "a.exr"}), Contains(".gkhalf"));
    CHECK_THAT(refusal({"--attrib", "channels", "x", "-o", "a.exr"}),
               Contains("name an attribute of your own"));
}

TEST_CASE("--help is answered without the checks a render needs", "[render_cli]")
{
    bool help = false;
    parse_command_line({"--help"}, help); // no -o: a render would be refused
    CHECK(help);
    const std::string text = help_text();
    // Every flag of the table, and the layer list from the AOV table.
    for (const char* flag : {"--scene NAME", "--frames RANGE", "--sample-half a|b",
                             "--join-halves A B", "--attrib NAME VALUE", "--runstats"})
        CHECK_THAT(text, Contains(flag));
    CHECK_THAT(text, Contains("guide_indirect.{R,G,B}"));
    for (const std::string& line : OIIO::Strutil::splits(text, "\n"))
        CHECK(line.size() <= 80);
}

TEST_CASE("the frames to render come from --frames or the shot's own range",
          "[render_cli]")
{
    const SceneDesc shot  = builtin_scene("cloud-anim");
    const SceneDesc still = builtin_scene("cloud");
    Options o             = parse({"--frames", "3-5", "-o", "shot.####.exr"});
    CHECK(frames_to_render(o, shot) == std::vector<int>{3, 4, 5});
    CHECK(frame_options(o, 4).output == "shot.0004.exr");
    o = parse({"-o", "shot.####.exr"});
    CHECK(frames_to_render(o, shot).size() == 48); // the scene's 1-48
    CHECK(frames_to_render(parse({"-o", "still.exr"}), still).empty());
    CHECK_THROWS_WITH(frames_to_render(parse({"-o", "still.exr"}), shot),
                      Contains("is a shot") && Contains("--frames"));
    CHECK_THROWS_WITH(frames_to_render(parse({"-o", "s.####.exr"}), still),
                      Contains("the scene is a still"));
    CHECK_THROWS_WITH(frames_to_render(parse({"--frames", "1-3", "-o", "out.exr"}), shot),
                      Contains("has no frame wildcard"));
    CHECK_THROWS_WITH(
        frames_to_render(parse({"--frames", "1-3", "--join-halves", "a.gkhalf",
                                "b.####.gkhalf", "-o", "s.####.exr"}),
                         shot),
        Contains("'a.gkhalf' has no frame wildcard"));
}

TEST_CASE("outputs that would overwrite each other are refused before a render",
          "[render_cli]")
{
    const Options o = parse({"-o", "same.exr", "--deep", "same.exr"});
    CHECK_THROWS_WITH(check_outputs({}, o), Contains("both name 'same.exr'"));
    CHECK_THROWS_WITH(check_outputs({}, parse({"-o", "out.png"})),
                      Contains("must end in .exr"));
}
