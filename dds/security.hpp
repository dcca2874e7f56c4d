#pragma once
/// DDS Security for a run (Fast DDS 2.9's builtin plugins: PKI-DH authentication,
/// Access-Permissions access control, AES-GCM-GMAC encryption). `formation certs DIR` writes
/// DIR with make_security_dir(): a certificate authority, one identity (ECDSA P-256 key and
/// certificate, subject "CN=<name>,O=Formation") per process of a run of up to `robots`
/// robots, and the governance and permissions documents signed by the CA (S/MIME).
///
/// Governance: every domain, no unauthenticated participant, join access control, discovery,
/// liveliness, metadata and data encrypted; read and write access control on every topic.
/// Permissions (one grant per identity, default DENY; everyone may subscribe to everything):
///   agent<i>: publish formation/robot<i>/{agent_state,command,record}
///   plant<i>: publish formation/robot<i>/plant_state
///   leader:   publish formation/leader, formation/leader_batch
///   launcher, formation-fault: publish formation/control
///   every identity (monitor too): formation/status and formation/resend/* (status reports and
///   lost-sample requests).
/// So agent 1 can write robot 1's commands, and nobody else can.

#include <filesystem>
#include <string>
#include <vector>

namespace eprosima::fastdds::dds {
class DomainParticipantQos;
}

namespace formation::dds {

/// The identities a run of `robots` robots needs: agent<i>, plant<i> (i < robots), leader,
/// monitor, launcher, formation-fault.
std::vector<std::string> security_identities(int robots);

/// The topics identity `name` may publish (fnmatch patterns), as in the permissions document.
std::vector<std::string> security_publish_topics(const std::string& name);

/// DIR/identities/<name>.{cert,key}.pem, DIR/ca.cert.pem, DIR/governance.p7s,
/// DIR/permissions.p7s.
struct SecurityFiles {
  std::filesystem::path ca_cert, cert, key, governance, permissions;
};
SecurityFiles security_files(const std::filesystem::path& dir, const std::string& name);

/// Throws std::invalid_argument naming the first missing file of identity `name`.
void check_security_files(const std::filesystem::path& dir, const std::string& name);

/// The participant properties that turn the three plugins on for identity `name`.
void add_security_properties(eprosima::fastdds::dds::DomainParticipantQos& qos,
                             const std::filesystem::path& dir, const std::string& name);

/// Writes a security directory for runs of up to `robots` robots with the openssl command
/// (which must be on PATH). Refuses a directory that already holds a CA. Throws
/// std::runtime_error on failure (with openssl's message).
void make_security_dir(const std::filesystem::path& dir, int robots);

}  // namespace formation::dds
