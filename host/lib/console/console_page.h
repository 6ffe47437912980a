// The live page of `--http` (host/web/console.html, embedded at build time):
// one page for capture and tracking, drawn from the state snapshots of
// console_state.h that it receives as Server-Sent Events.
#pragma once

namespace vsn {

const char* ConsolePage();

}  // namespace vsn
