#pragma once

namespace bearnav::test {

// A CYCLONEDDS_URI that keeps Cyclone on loopback: unicast discovery to ourselves, and room for
// more than the default 9 participants per domain on this host.
constexpr const char* kCycloneLoopbackConfig =
    "<CycloneDDS xmlns=\"https://cdds.io/config\"><Domain id=\"any\"><General><Interfaces>"
    "<NetworkInterface name=\"lo\"/></Interfaces><AllowMulticast>false</AllowMulticast>"
    "</General><Discovery><ParticipantIndex>auto</ParticipantIndex>"
    "<MaxAutoParticipantIndex>30</MaxAutoParticipantIndex><Peers><Peer address=\"127.0.0.1\"/>"
    "</Peers></Discovery></Domain></CycloneDDS>";

}  // namespace bearnav::test
