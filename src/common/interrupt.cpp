// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "interrupt.h"

#include <cassert>
#include <csignal>
#include <cstring>

#include <unistd.h>

#include "atomic_output.h"

namespace gk {

namespace {

// Plain globals: the handler may only touch lock-free atomics and memory
// that does not change while it is installed.
std::atomic<bool> g_requested{false};
std::atomic<bool> g_installed{false};
const char* g_notice = "";
struct sigaction g_previous {};

extern "C" void on_interrupt(int signal_number)
{
    if (g_requested.exchange(true)) {
        // The second: end now, as the default action would, leaving no
        // temporaries of the writes in progress.
        remove_temporaries_in_signal_handler();
        ::signal(signal_number, SIG_DFL);
        ::raise(signal_number);
        return;
    }
    const ssize_t ignored = ::write(STDERR_FILENO, g_notice, std::strlen(g_notice));
    (void)ignored;
}

} // namespace

InterruptRequest::InterruptRequest(const char* notice)
{
    [[maybe_unused]] const bool was_installed = g_installed.exchange(true);
    assert(!was_installed && "one InterruptRequest at a time");
    g_notice = notice;
    g_requested.store(false);
    // Installed now, the temporaries' handler is the one restored at the
    // end, rather than skipped by a first write that finds this one.
    install_temporary_cleanup();
    ::sigaction(SIGINT, nullptr, &g_previous);
    if (g_previous.sa_handler == SIG_IGN) return; // nohup and background jobs
    struct sigaction action {};
    action.sa_handler = on_interrupt;
    action.sa_flags   = SA_RESTART; // the work goes on after the first
    sigemptyset(&action.sa_mask);
    ::sigaction(SIGINT, &action, nullptr);
}

InterruptRequest::~InterruptRequest()
{
    ::sigaction(SIGINT, &g_previous, nullptr);
    g_installed.store(false);
}

const std::atomic<bool>& InterruptRequest::flag() const
{
    return g_requested;
}

} // namespace gk
