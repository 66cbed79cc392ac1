#include "render/gl/shader_program.h"

#include <gtest/gtest.h>

#include "render/gl_test_context.h"
#include "render/shader_sources.h"

namespace crownprep::render {
namespace {

TEST(ShaderProgram, CompileErrorIsAMessageWithStageAndLog) {
    CROWNPREP_REQUIRE_GL();
    auto p = gl::ShaderProgram::create("#version 330 core\nvoid main() { gl_Position = vec4(0); }\n",
                                       "#version 330 core\nout vec4 c;\nvoid main() { c = undefined_thing; }\n",
                                       "broken");
    ASSERT_FALSE(p);
    EXPECT_EQ(p.error().code, geo::ErrorCode::InvalidInput);
    EXPECT_NE(p.error().message.find("broken fragment shader failed to compile"), std::string::npos)
        << p.error().message;
    EXPECT_NE(p.error().message.find("undefined_thing"), std::string::npos) << p.error().message;
}

TEST(ShaderProgram, LinkErrorIsAMessage) {
    CROWNPREP_REQUIRE_GL();
    // A fragment stage without main() compiles but cannot link.
    auto p = gl::ShaderProgram::create("#version 330 core\nvoid main() { gl_Position = vec4(0); }\n",
                                       "#version 330 core\nout vec4 c;\nvoid helper() { c = vec4(1); }\n",
                                       "mismatch");
    ASSERT_FALSE(p);
    EXPECT_NE(p.error().message.find("link"), std::string::npos) << p.error().message;
    EXPECT_NE(p.error().message.find("mismatch"), std::string::npos) << p.error().message;
}

TEST(ShaderProgram, EmptySourceIsAnError) {
    CROWNPREP_REQUIRE_GL();
    auto p = gl::ShaderProgram::create("", "", "empty");
    ASSERT_FALSE(p);
    EXPECT_NE(p.error().message.find("vertex"), std::string::npos);
}

TEST(ShaderProgram, EmbeddedShadersCompile) {
    CROWNPREP_REQUIRE_GL();
    for (const char* name : {"mesh", "lines", "background", "flat"}) {
        auto p = gl::ShaderProgram::create(shader_source(std::string(name) + ".vert"),
                                           shader_source(std::string(name) + ".frag"), name);
        EXPECT_TRUE(p) << p.error().message;
    }
}

}  // namespace
}  // namespace crownprep::render
