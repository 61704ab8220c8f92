#pragma once
// DDS Security (authentication, access control, encryption; DDS Security 1.1
// with Cyclone's builtin plugins) for a participant.
//
// The files come from deploy/pki/make-pki.sh, whose layout is:
//   <dir>/identity_ca.pem, <dir>/permissions_ca.pem, <dir>/governance.p7s
//   <dir>/identities/<identity>/{cert.pem, key.pem, permissions.p7s}
// With security on, a participant talks only to participants whose
// certificate the same identity CA signed and whose permissions the same
// permissions CA signed; what each may publish or subscribe is its
// permissions file (docs/deploy.md).

#include <filesystem>
#include <string>

namespace teleop::transport {

/// Absolute paths of the six files of one identity.
struct SecurityFiles {
  std::filesystem::path identity_ca;           // PEM X.509, signs identity certificates
  std::filesystem::path identity_certificate;  // PEM X.509 of this identity
  std::filesystem::path private_key;           // PEM, mode 0600 or stricter
  std::filesystem::path permissions_ca;        // PEM X.509, signs governance and permissions
  std::filesystem::path governance;            // S/MIME-signed governance XML
  std::filesystem::path permissions;           // S/MIME-signed permissions XML of this identity
};

/// The files of `identity` (a process name: plant_sim, master_node,
/// slave_node, function_coordinator, recorder, ...) under `dir`, as written
/// by make-pki.sh; relative paths are made absolute against the current
/// directory. Every file is opened for reading (as the calling user) before
/// anything is returned.
///
/// Throws TransportError naming the first file (in the order of the struct)
/// that is missing, unreadable or not a regular file, with the errno text;
/// also for a private key that its group or others may access (mode & 077:
/// `chmod 600` it), an identity that is empty or not [A-Za-z0-9_.-], or a
/// path Cyclone's configuration cannot carry ('$' would be taken for an
/// environment variable, ',' ends a URI in the configuration list).
[[nodiscard]] SecurityFiles security_files(const std::filesystem::path& dir,
                                           const std::string& identity);

/// A <CycloneDDS><Domain id="any"><Security>…</Security></Domain></CycloneDDS>
/// fragment (one line) with file: URIs (XML-escaped) for these files and
/// Cyclone's builtin plugins, for a participant's configuration list:
///   Participant(domain, security_config_xml(files) + ",file:///etc/teleop/two-host.xml")
/// Put it FIRST: Cyclone keeps every Security element of the list and uses
/// the first, so a Security element in the file would otherwise win.
/// Throws TransportError for a path containing '$' or ','.
[[nodiscard]] std::string security_config_xml(const SecurityFiles& files);

}  // namespace teleop::transport
