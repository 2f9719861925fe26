#include "crash_report.h"

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <mutex>

#include <unistd.h>

#include "atomic_output.h"

namespace gk {

namespace {

// What runs now, for the handler, which may only read plain memory and call
// async-signal-safe functions (write, unlink, sigaction).
char g_culprit[1024];
std::atomic<bool> g_attributed{false};

constexpr int kFatalSignals[] = {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT};
struct sigaction g_previous[sizeof(kFatalSignals) / sizeof(kFatalSignals[0])];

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

extern "C" void report_crash(int signal_number)
{
    if (g_attributed.load(std::memory_order_acquire)) {
        write_text(program_invocation_short_name); // glibc's, set before main
        write_text(": error: crashed in ");
        write_text(g_culprit);
        write_text(" (");
        write_text(signal_name(signal_number));
        write_text("); no output was written. The fault is in that code: report it to "
                   "its author, or run without it.\n");
    }
    remove_temporaries_in_signal_handler();
    // The previous action (the default, or a sanitizer's report) handles the
    // signal again: a fault re-executes the faulting instruction on return,
    // and abort() raises once more.
    for (size_t i = 0; i < sizeof(kFatalSignals) / sizeof(kFatalSignals[0]); ++i)
        if (kFatalSignals[i] == signal_number)
            ::sigaction(signal_number, &g_previous[i], nullptr);
    if (signal_number != SIGSEGV && signal_number != SIGBUS && signal_number != SIGFPE &&
        signal_number != SIGILL)
        ::raise(signal_number);
}

void install_crash_handlers()
{
    static std::once_flag once;
    std::call_once(once, [] {
        for (size_t i = 0; i < sizeof(kFatalSignals) / sizeof(kFatalSignals[0]); ++i) {
            struct sigaction action {};
            action.sa_handler = report_crash;
            action.sa_flags   = 0;
            sigemptyset(&action.sa_mask);
            ::sigaction(kFatalSignals[i], &action, &g_previous[i]);
        }
    });
}

void set_culprit(const std::string& culprit)
{
    const size_t n = std::min(culprit.size(), sizeof(g_culprit) - 1);
    g_attributed.store(false, std::memory_order_release);
    std::memcpy(g_culprit, culprit.data(), n);
    g_culprit[n] = '\0';
    g_attributed.store(!culprit.empty(), std::memory_order_release);
}

} // namespace

CrashAttribution::CrashAttribution(const std::string& culprit)
{
    install_crash_handlers();
    if (g_attributed.load(std::memory_order_acquire)) previous_ = g_culprit;
    set_culprit(culprit);
}

CrashAttribution::~CrashAttribution()
{
    set_culprit(previous_);
}

} // namespace gk
