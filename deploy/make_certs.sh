#!/usr/bin/env bash
# A self-signed CA and certificates signed by it, for trying TLS out (not for production: use your
# organisation's CA there). Needs the openssl command (Debian: apt-get install openssl).
#
#   bash deploy/make_certs.sh DIR [HOST...]
#
# writes into DIR:
#   ca.pem, ca.key          the CA (give ca.pem to clients: qdstar --tls-ca DIR/ca.pem, or $QDSTAR_TLS_CA)
#   server.pem, server.key  the server's certificate for localhost, 127.0.0.1, ::1 and each HOST
#                           (qdstard serve --tls-cert DIR/server.pem --tls-key DIR/server.key)
#   client.pem, client.key  a client certificate, for a server that requires one
#                           (qdstard serve --tls-client-ca DIR/ca.pem; qdstar --tls-cert, --tls-key)
# Keys are EC P-256, readable by their owner only; certificates are valid for 825 days.
set -euo pipefail

if [[ $# -lt 1 ]]; then
  echo "usage: bash deploy/make_certs.sh DIR [HOST...]" >&2
  exit 2
fi
dir=$1
shift
command -v openssl >/dev/null || { echo "make_certs.sh: the openssl command is needed (apt-get install openssl)" >&2; exit 1; }
mkdir -p "$dir"
umask 077

san="DNS:localhost,IP:127.0.0.1,IP:::1"
for h in "$@"; do
  if [[ $h =~ ^[0-9.]+$ || $h == *:* ]]; then san+=",IP:$h"; else san+=",DNS:$h"; fi
done

key() { openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 -out "$1" 2>/dev/null; }

key "$dir/ca.key"
openssl req -x509 -new -key "$dir/ca.key" -sha256 -days 825 -subj "/CN=qdstar test CA" \
  -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,keyCertSign,cRLSign" -out "$dir/ca.pem"

leaf() {  # name, common name, extended key usage, subjectAltName (optional)
  local name=$1 cn=$2 eku=$3 alt=${4:-}
  key "$dir/$name.key"
  openssl req -new -key "$dir/$name.key" -subj "/CN=$cn" -out "$dir/$name.csr"
  {
    echo "basicConstraints=CA:FALSE"
    echo "keyUsage=critical,digitalSignature"
    echo "extendedKeyUsage=$eku"
    [[ -n $alt ]] && echo "subjectAltName=$alt"
  } >"$dir/$name.ext"
  openssl x509 -req -in "$dir/$name.csr" -CA "$dir/ca.pem" -CAkey "$dir/ca.key" -CAcreateserial -sha256 -days 825 \
    -extfile "$dir/$name.ext" -out "$dir/$name.pem" 2>/dev/null
  rm -f "$dir/$name.csr" "$dir/$name.ext"
}
leaf server localhost serverAuth "$san"
leaf client "qdstar client" clientAuth
rm -f "$dir/ca.srl"
chmod 644 "$dir/ca.pem" "$dir/server.pem" "$dir/client.pem"
echo "make_certs.sh: wrote $dir/{ca,server,client}.{pem,key} (server names: $san)"
