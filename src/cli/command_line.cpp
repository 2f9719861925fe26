// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "cli/command_line.h"

#include <cctype>

#include <OpenImageIO/strutil.h>

namespace gk::cli {

using OIIO::Strutil::fmt::format;

namespace {

bool is_identifier_start(char c)
{
    return std::isalpha((unsigned char)c) || c == '_';
}
bool is_identifier_char(char c)
{
    return std::isalnum((unsigned char)c) || c == '_';
}

// Does text[pos..] start with "identifier="?
bool starts_modifier(const std::string& text, size_t pos)
{
    if (pos >= text.size() || !is_identifier_start(text[pos])) return false;
    while (pos < text.size() && is_identifier_char(text[pos]))
        ++pos;
    return pos < text.size() && text[pos] == '=';
}

// Shell-quotes a token for display, so the caret lands under what was typed.
std::string shown(const std::string& token)
{
    bool plain =
        !token.empty() && token.find_first_of(" \t\"'$\\*?") == std::string::npos;
    return plain ? token : "'" + token + "'";
}

} // namespace

bool is_command(const std::string& token)
{
    if (token.size() < 2 || token[0] != '-') return false;
    return !(std::isdigit((unsigned char)token[1]) || token[1] == '.');
}

bool parse_command_token(const std::string& token, CommandToken& out, std::string& error)
{
    size_t colon = token.find(':');
    out.name     = token.substr(0, colon);
    out.modifiers.clear();
    while (colon != std::string::npos) {
        size_t start = colon + 1;
        if (!starts_modifier(token, start)) {
            error = format("modifier '{}' of {} is not of the form name=value",
                           token.substr(start), out.name);
            return false;
        }
        // The value runs to the next ':' that starts another name=value.
        size_t next = token.find(':', start);
        while (next != std::string::npos && !starts_modifier(token, next + 1))
            next = token.find(':', next + 1);
        std::string item =
            token.substr(start, next == std::string::npos ? next : next - start);
        size_t eq        = item.find('=');
        std::string name = item.substr(0, eq);
        if (!out.modifiers.emplace(name, item.substr(eq + 1)).second) {
            error = format("modifier '{}' is given twice to {}", name, out.name);
            return false;
        }
        colon = next;
    }
    return true;
}

std::string mark_token(const std::vector<std::string>& args, int index)
{
    std::string line, marks;
    for (int i = 0; i < int(args.size()); ++i) {
        std::string word = shown(args[i]);
        if (i) {
            line += ' ';
            marks += ' ';
        }
        line += word;
        marks += std::string(word.size(), i == index ? '^' : ' ');
    }
    while (!marks.empty() && marks.back() == ' ')
        marks.pop_back();
    return "    " + line + "\n    " + marks;
}

} // namespace gk::cli
