// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "crash_report.h"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>

#include <unistd.h>

#include "atomic_output.h"

namespace gk {

namespace {

// What runs now, for the handler, which may only read plain memory and call
// async-signal-safe functions (write, unlink, sigaction, raise).
char g_culprit[1024];
std::atomic<bool> g_attributed{false};

constexpr int kFatalSignals[] = {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT};
constexpr size_t kNumSignals  = sizeof(kFatalSignals) / sizeof(kFatalSignals[0]);
struct sigaction g_previous[kNumSignals];

const char* signal_name(int signal_number)
{
    switch (signal_number) {
    case SIGSEGV:
        return "SIGSEGV, an invalid memory access";
    case SIGBUS:
        return "SIGBUS, an invalid memory access";
    case SIGFPE:
        return "SIGFPE, an arithmetic fault";
    case SIGILL:
        return "SIGILL, an illegal instruction";
    default:
        return "SIGABRT, an abort";
    }
}

void write_text(const char* text)
{
    (void)!::write(STDERR_FILENO, text, std::strlen(text));
}

extern "C" void report_crash(int signal_number, siginfo_t* info, void*)
{
    if (g_attributed.load(std::memory_order_seq_cst)) {
        write_text(program_invocation_short_name); // glibc's, set before main
        write_text(": error: crashed in ");
        write_text(g_culprit);
        write_text(" (");
        write_text(signal_name(signal_number));
        write_text("); the output being made was not written. The fault is in that "
                   "code: report it to its author, or run without it.\n");
    }
    remove_temporaries_in_signal_handler();
    // The previous action (the default, or a sanitizer's report) takes the
    // signal again: a fault re-executes its instruction on return; a signal
    // that was sent (kill, raise, abort) is raised once more, and arrives
    // when this handler returns.
    for (size_t i = 0; i < kNumSignals; ++i)
        if (kFatalSignals[i] == signal_number)
            ::sigaction(signal_number, &g_previous[i], nullptr);
    const bool sent = info == nullptr || info->si_code <= 0 || signal_number == SIGABRT;
    if (sent) ::raise(signal_number);
}

/// exit() inside attributed code (a plugin's run or static constructors)
/// would end the program with the plugin's status, often 0, having written
/// nothing: it is reported, and the program fails.
void report_exit_in_attributed_code()
{
    if (!g_attributed.load(std::memory_order_seq_cst)) return;
    write_text(program_invocation_short_name);
    write_text(": error: exit() was called in ");
    write_text(g_culprit);
    write_text("; the output being made was not written. The fault is in that code: "
               "report it to its author, or run without it.\n");
    remove_temporaries_in_signal_handler();
    std::fflush(nullptr); // what was printed before (--info, --rmslab) is kept
    ::_exit(1);
}

/// An alternate stack for this thread if it has none (a sanitizer may have
/// made one), so that a stack overflow still reaches the handler.
void ensure_alternate_stack()
{
    stack_t current{};
    if (::sigaltstack(nullptr, &current) != 0 || !(current.ss_flags & SS_DISABLE)) return;
    static const size_t size = std::max<size_t>(SIGSTKSZ, 64 * 1024);
    static void* memory      = std::malloc(size); // for the life of the process
    stack_t alternate{};
    alternate.ss_sp   = memory;
    alternate.ss_size = size;
    if (memory) ::sigaltstack(&alternate, nullptr);
}

void install_crash_handlers()
{
    static std::once_flag once;
    std::call_once(once, [] {
        ensure_alternate_stack();
        for (size_t i = 0; i < kNumSignals; ++i) {
            struct sigaction action {};
            action.sa_sigaction = report_crash;
            action.sa_flags     = SA_SIGINFO | SA_ONSTACK;
            // SIGINT and the like wait: the process is to die of the fault.
            sigemptyset(&action.sa_mask);
            for (int deferred : {SIGINT, SIGTERM, SIGHUP})
                sigaddset(&action.sa_mask, deferred);
            ::sigaction(kFatalSignals[i], &action, &g_previous[i]);
        }
    });
}

void set_culprit(const std::string& culprit)
{
    const size_t n = std::min(culprit.size(), sizeof(g_culprit) - 1);
    g_attributed.store(false, std::memory_order_seq_cst);
    std::atomic_signal_fence(std::memory_order_seq_cst); // the copy stays after
    std::memcpy(g_culprit, culprit.data(), n);
    g_culprit[n] = '\0';
    std::atomic_signal_fence(std::memory_order_seq_cst); // and before
    g_attributed.store(!culprit.empty(), std::memory_order_seq_cst);
}

} // namespace

CrashAttribution::CrashAttribution(const std::string& culprit)
{
    install_crash_handlers();
    // Registered at every attribution, so that it is the last registered and
    // runs first: before the exit handlers and static destructors of what
    // was set up since (OIIO's, TBB's, the plugin's), while workers of the
    // plugin may still run. Each is a few bytes; a run attributes a few
    // calls a frame.
    std::atexit(report_exit_in_attributed_code);
    if (g_attributed.load(std::memory_order_seq_cst)) previous_ = g_culprit;
    set_culprit(culprit);
}

CrashAttribution::~CrashAttribution()
{
    set_culprit(previous_);
}

} // namespace gk
