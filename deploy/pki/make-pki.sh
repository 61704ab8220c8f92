#!/usr/bin/env bash
# make-pki.sh — the DDS Security files of a teleop system (DDS Security 1.1,
# Cyclone DDS builtin plugins), made with openssl on ONE machine and copied
# to the others (docs/deploy.md says which file goes where).
#
#   make-pki.sh [options] DIR [IDENTITY[:ROLE] ...]
#
# DIR gets (the layout teleop::transport::security_files() reads):
#   ca/                  the two CA keys (identity_ca.key, permissions_ca.key,
#                        0600, dir 0700) and openssl ca's files: keep them on
#                        this machine only, never copy them to a site
#   identity_ca.pem      signs the identities (authentication)
#   permissions_ca.pem   signs governance and permissions (access control)
#   governance.xml, governance.p7s              the domain's protection rules
#   identities/<name>/cert.pem                  the identity's certificate
#   identities/<name>/key.pem                   its private key (0600)
#   identities/<name>/permissions.xml, .p7s     what it may publish/subscribe
#
# IDENTITY is a process name; its role decides the grants (least
# privilege: each process may publish only what it produces):
#   plant_sim             pub sensor, plant_truth          sub actuation
#   master_node, slave_node
#                         pub state, actuation             sub sensor, accel_cmd
#   function_coordinator  pub accel_cmd, function_status,  sub state, control_request
#                             control_reply
#   recorder              —                                sub plant_truth, function_status,
#                                                              control_reply
#   operator              pub control_request              sub control_reply
#                         (teleop_ctl: only an operator may switch, clutch or retune)
#   all                   pub and sub every teleop topic (test and diagnostic tools)
# Everyone publishes and subscribes teleop/heartbeat. The role defaults to
# the name when the name is one of the roles ("plant_sim" = "plant_sim:plant_sim");
# other names need one ("master_node_2:master_node", "probe:all").
# Without identities: plant_sim master_node slave_node function_coordinator recorder operator.
#
# Re-running is safe: existing keys and certificates are kept (delete
# identities/<name> to renew one), missing ones are made, and every
# governance/permissions XML is signed again — so to change a rule, edit the
# XML and re-run.
#
# Options:
#   --domains MIN-MAX   domain ids the governance and permissions cover (default 0-230)
#   --system-id ID      grant only partition teleop.ID (default: teleop.*, any system)
#   --days N            validity of new identity certificates and permissions
#                       grants, days (default 365) ...
#   --backdate-days N   ... counted from N days ago (default 1, so that a peer
#                       whose clock is a little behind accepts them)
#   --ca-days N         validity of new CA certificates, days (default 3650)
#   --org NAME          O= of the certificate subjects (default teleop)
#   -h, --help
set -euo pipefail

usage() { sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; }
die() { echo "make-pki.sh: $*" >&2; exit 2; }

domains="0-230"
system_id=""
days=365
backdate=1
ca_days=3650
org="teleop"
args=()
while [ $# -gt 0 ]; do
  case "$1" in
    --domains) domains=${2:?--domains needs MIN-MAX}; shift 2 ;;
    --system-id) system_id=${2:?--system-id needs an id}; shift 2 ;;
    --days) days=${2:?--days needs a number}; shift 2 ;;
    --backdate-days) backdate=${2:?--backdate-days needs a number}; shift 2 ;;
    --ca-days) ca_days=${2:?--ca-days needs a number}; shift 2 ;;
    --org) org=${2:?--org needs a name}; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    --) shift; args+=("$@"); break ;;
    -*) die "unknown option $1 (see --help)" ;;
    *) args+=("$1"); shift ;;
  esac
done
[ ${#args[@]} -ge 1 ] || { usage >&2; exit 2; }
command -v openssl >/dev/null 2>&1 || die "openssl not found (apt-get install openssl)"

dir=${args[0]}
identities=("${args[@]:1}")
[ ${#identities[@]} -gt 0 ] || identities=(plant_sim master_node slave_node function_coordinator recorder operator)

[[ $domains =~ ^([0-9]+)-([0-9]+)$ ]] || die "--domains must be MIN-MAX, got '$domains'"
dmin=${BASH_REMATCH[1]} dmax=${BASH_REMATCH[2]}
if [ "$dmin" -gt "$dmax" ] || [ "$dmax" -gt 230 ]; then die "--domains: need 0 <= MIN <= MAX <= 230, got $domains"; fi
[[ $days =~ ^[1-9][0-9]*$ ]] || die "--days must be a positive integer"
[[ $backdate =~ ^[0-9]+$ ]] || die "--backdate-days must be a non-negative integer"
[[ $ca_days =~ ^[1-9][0-9]*$ ]] || die "--ca-days must be a positive integer"
[[ $org =~ ^[A-Za-z0-9_.\ -]+$ ]] || die "--org may use letters, digits, space, '_', '.', '-' only"
if [ -n "$system_id" ]; then
  [[ $system_id =~ ^[A-Za-z0-9_-]{1,64}$ ]] || die "--system-id may use [A-Za-z0-9_-] only"
  partition="teleop.$system_id"
else
  partition="teleop.*"
fi

umask 077
mkdir -p "$dir/ca" "$dir/identities"
chmod 700 "$dir/ca"
chmod 755 "$dir" "$dir/identities"

# --- the two CAs ------------------------------------------------------------
# Validity windows start in the past (--backdate-days), so that a host whose
# clock is a little behind this one's accepts what is made now:
# certificates and grants [now - backdate, now - backdate + days), the CAs
# [now - backdate - 1 day, ... + ca-days). openssl ca, not x509/req -x509:
# only it can set a start date.
now=$(date -u +%s)
start=$(( now - backdate * 86400 ))
end=$(( start + days * 86400 ))
ca_start=$(( start - 86400 ))
ca_end=$(( ca_start + ca_days * 86400 ))
asn1_time() { date -u -d "@$1" +%Y%m%d%H%M%SZ; }
cnf="$dir/ca/openssl.cnf"
for ca in identity_ca permissions_ca; do
  [ -f "$dir/ca/$ca.index" ] || : > "$dir/ca/$ca.index"
  [ -f "$dir/ca/$ca.serial" ] || openssl rand -hex 8 > "$dir/ca/$ca.serial"
done
mkdir -p "$dir/ca/newcerts"
ca_section() {  # name: openssl ca's section for the CA of that name
  cat <<EOF
[ $1 ]
database = $dir/ca/$1.index
serial = $dir/ca/$1.serial
certificate = $dir/$1.pem
private_key = $dir/ca/$1.key
new_certs_dir = $dir/ca/newcerts
default_md = sha256
unique_subject = no
policy = policy_teleop
EOF
}
{
  echo "# made by make-pki.sh"
  ca_section identity_ca
  echo "x509_extensions = ext_identity"
  ca_section permissions_ca
  cat <<EOF
[ policy_teleop ]
organizationName = supplied
commonName = supplied
[ ext_identity ]
basicConstraints = critical, CA:FALSE
keyUsage = critical, digitalSignature, keyAgreement
[ ext_identity_ca ]
basicConstraints = critical, CA:TRUE
keyUsage = critical, keyCertSign, cRLSign
[ ext_permissions_ca ]
# It signs the S/MIME documents itself: digitalSignature too.
basicConstraints = critical, CA:TRUE
keyUsage = critical, keyCertSign, cRLSign, digitalSignature
EOF
} > "$cnf"

# openssl ca, output kept for when it fails.
run_ca() {  # what, openssl ca arguments...
  local what=$1
  shift
  if ! openssl ca -batch -config "$cnf" -notext "$@" 2>"$dir/ca/last-error.txt"; then
    cat "$dir/ca/last-error.txt" >&2
    die "signing $what failed"
  fi
  rm -f "$dir/ca/last-error.txt"
}

# EC P-256 keys: supported by Cyclone's builtin authentication plugin
# (ECDSA-SHA256 + ECDH), and much cheaper in the handshake than RSA.
make_ca() {  # name CN
  local name=$1 cn=$2
  if [ -f "$dir/ca/$name.key" ] && [ -f "$dir/$name.pem" ]; then return; fi
  if [ -f "$dir/ca/$name.key" ] || [ -f "$dir/$name.pem" ]; then
    die "$dir has only one of ca/$name.key and $name.pem: restore the other or remove both"
  fi
  openssl ecparam -name prime256v1 -genkey -noout -out "$dir/ca/$name.key"
  chmod 600 "$dir/ca/$name.key"
  openssl req -new -sha256 -key "$dir/ca/$name.key" -subj "/O=$org/CN=$cn" -out "$dir/ca/$name.csr"
  run_ca "the $name certificate" -name "$name" -selfsign -extensions "ext_$name" \
    -in "$dir/ca/$name.csr" -out "$dir/$name.pem" \
    -startdate "$(asn1_time "$ca_start")" -enddate "$(asn1_time "$ca_end")"
  rm -f "$dir/ca/$name.csr"
  chmod 644 "$dir/$name.pem"
  echo "made $dir/$name.pem"
}
make_ca identity_ca "teleop identity CA"
make_ca permissions_ca "teleop permissions CA"

# S/MIME signature with the permissions CA (Cyclone wants -text).
sign() {  # xml p7s
  openssl smime -sign -text -in "$1" -out "$2.tmp" \
    -signer "$dir/permissions_ca.pem" -inkey "$dir/ca/permissions_ca.key"
  chmod 644 "$2.tmp"
  mv "$2.tmp" "$2"
}

# --- governance ---------------------------------------------------------------
# Only authenticated participants with a valid permissions file may join;
# discovery and liveliness traffic is encrypted; every topic's samples are
# encrypted (AES-GCM) and its submessages signed, and reading and writing
# need a grant. rtps_protection NONE: whole-message protection would add a
# second MAC per packet for nothing the topic rules do not already give.
gov="$dir/governance.xml"
if [ ! -f "$gov" ]; then
  cat > "$gov" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- teleop governance (made by make-pki.sh; edit and re-run make-pki.sh to re-sign). -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>$dmin</min><max>$dmax</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>SIGN</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
  chmod 644 "$gov"
fi
sign "$gov" "$dir/governance.p7s"

# --- identities -------------------------------------------------------------
all_topics="sensor state accel_cmd actuation function_status plant_truth heartbeat control_request control_reply"
grants() {  # role -> "pub topics|sub topics" (without the teleop/ prefix)
  case "$1" in
    plant_sim) echo "sensor plant_truth heartbeat|actuation heartbeat" ;;
    master_node|slave_node) echo "state actuation heartbeat|sensor accel_cmd heartbeat" ;;
    function_coordinator) echo "accel_cmd function_status control_reply heartbeat|state control_request heartbeat" ;;
    recorder) echo "heartbeat|plant_truth function_status control_reply heartbeat" ;;
    operator) echo "control_request heartbeat|control_reply heartbeat" ;;
    all) echo "$all_topics|$all_topics" ;;
    *) return 1 ;;
  esac
}
# publish|subscribe PARTITIONS TOPICS...: one rule of an allow_rule, for the
# topics (without the teleop/ prefix) in PARTITIONS (<partition> elements).
rule_xml() {
  local kind=$1 partitions=$2 t
  shift 2
  echo "        <$kind>"
  echo "          <topics>"
  for t in "$@"; do echo "            <topic>teleop/$t</topic>"; done
  echo "          </topics>"
  echo "          <partitions>$partitions</partitions>"
  echo "        </$kind>"
}

for spec in "${identities[@]}"; do
  name=${spec%%:*}
  role=${spec#*:}
  [ "$role" != "$spec" ] || role=$name
  if [[ ! $name =~ ^[A-Za-z0-9_.-]{1,64}$ ]] || [ "$name" = . ] || [ "$name" = .. ]; then
    die "identity '$name': use 1..64 of [A-Za-z0-9_.-]"
  fi
  g=$(grants "$role") || die "identity '$name': unknown role '$role' (plant_sim, master_node, slave_node, function_coordinator, recorder, operator, all); give one as $name:ROLE"
  pub=${g%%|*} sub=${g#*|}
  others=""
  for t in $all_topics; do
    [[ " $pub $sub " == *" $t "* ]] || others+=" $t"
  done
  id="$dir/identities/$name"
  mkdir -p "$id"
  chmod 755 "$id"
  if [ ! -f "$id/key.pem" ] || [ ! -f "$id/cert.pem" ]; then
    openssl ecparam -name prime256v1 -genkey -noout -out "$id/key.pem"
    chmod 600 "$id/key.pem"
    openssl req -new -sha256 -key "$id/key.pem" -subj "/O=$org/CN=$name" -out "$id/cert.csr"
    run_ca "the certificate of $name" -name identity_ca -in "$id/cert.csr" -out "$id/cert.pem" \
      -startdate "$(asn1_time "$start")" -enddate "$(asn1_time "$end")"
    rm -f "$id/cert.csr" "$id/permissions.xml"
    chmod 644 "$id/cert.pem"
    echo "made identity $name ($role)"
  fi
  if [ ! -f "$id/permissions.xml" ]; then
    # subject_name must be the certificate's subject exactly as openssl prints it in RFC 2253 form.
    subject=$(openssl x509 -noout -subject -nameopt RFC2253 -in "$id/cert.pem" | sed 's/^subject=//')
    not_before=$(date -u -d "@$start" +%Y-%m-%dT%H:%M:%S)
    not_after=$(date -u -d "@$end" +%Y-%m-%dT%H:%M:%S)
    # shellcheck disable=SC2086  # word splitting of the topic lists is intended
    {
      cat <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- teleop permissions of $name, role $role (made by make-pki.sh; edit and re-run make-pki.sh to re-sign). -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="$name">
      <subject_name>$subject</subject_name>
      <validity>
        <not_before>$not_before</not_before>
        <not_after>$not_after</not_after>
      </validity>
      <allow_rule>
        <domains><id_range><min>$dmin</min><max>$dmax</max></id_range></domains>
EOF
      ours="<partition>$partition</partition><partition>$partition.m*</partition>"
      rule_xml publish "$ours" $pub
      rule_xml subscribe "$ours" $sub
      if [ -n "$others" ]; then
        cat <<EOF
        <!-- Every teleop process creates all topics, and a topic may be
             created only when some allow rule names it. These are named for
             a partition no system uses (a system's is teleop.<id>), so no
             reader or writer of this identity can ever use them. -->
EOF
        rule_xml subscribe "<partition>no-access</partition>" $others
      fi
      cat <<EOF
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
    } > "$id/permissions.xml"
    chmod 644 "$id/permissions.xml"
  fi
  sign "$id/permissions.xml" "$id/permissions.p7s"
done
echo "PKI in $dir: copy it without ca/ (docs/deploy.md)"
