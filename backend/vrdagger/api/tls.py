"""A self-signed certificate for `vrdagger up --tls`: headsets need HTTPS (a secure context) for WebXR on a LAN.

The certificate names localhost, 127.0.0.1, this machine's host name and its LAN addresses, is valid for a year,
and is kept (with its key) under DATA_DIR/../tls/ so that a headset that accepted it once keeps accepting it.
It is regenerated when it expires or when the addresses it names no longer cover the bind address.
"""

from __future__ import annotations

import datetime as dt
import ipaddress
import socket
from pathlib import Path

CERT_NAME, KEY_NAME = "vrdagger-cert.pem", "vrdagger-key.pem"


def lan_addresses() -> list[str]:
    """This machine's IPv4 addresses (best effort, no network traffic: a UDP connect sends nothing)."""
    found = {"127.0.0.1"}
    try:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
            probe.connect(("10.255.255.255", 1))
            found.add(probe.getsockname()[0])
    except OSError:
        pass
    try:
        for info in socket.getaddrinfo(socket.gethostname(), None, socket.AF_INET):
            found.add(str(info[4][0]))
    except OSError:
        pass
    return sorted(found)


def _covers(cert_path: Path, names: list[str], addresses: list[str]) -> bool:
    from cryptography import x509

    try:
        cert = x509.load_pem_x509_certificate(cert_path.read_bytes())
    except (OSError, ValueError):
        return False
    if cert.not_valid_after_utc < dt.datetime.now(dt.UTC) + dt.timedelta(days=1):
        return False
    try:
        san = cert.extensions.get_extension_for_class(x509.SubjectAlternativeName).value
    except x509.ExtensionNotFound:
        return False
    have = {str(ip) for ip in san.get_values_for_type(x509.IPAddress)} | set(san.get_values_for_type(x509.DNSName))
    return set(names) | set(addresses) <= have


def ensure_certificate(directory: Path, host: str | None = None) -> tuple[Path, Path]:
    """(certificate, key) paths under `directory`, creating a self-signed pair when needed."""
    from cryptography import x509
    from cryptography.hazmat.primitives import hashes, serialization
    from cryptography.hazmat.primitives.asymmetric import ec
    from cryptography.x509.oid import NameOID

    directory.mkdir(parents=True, exist_ok=True)
    cert_path, key_path = directory / CERT_NAME, directory / KEY_NAME
    names = sorted({"localhost", socket.gethostname()})
    addresses = lan_addresses()
    if host:
        try:
            if not ipaddress.ip_address(host).is_unspecified:
                addresses = sorted({*addresses, host})
        except ValueError:
            names = sorted({*names, host})
    if cert_path.is_file() and key_path.is_file() and _covers(cert_path, names, addresses):
        return cert_path, key_path
    key = ec.generate_private_key(ec.SECP256R1())
    subject = x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, "vrdagger (self-signed)")])
    now = dt.datetime.now(dt.UTC)
    san = [x509.DNSName(n) for n in names] + [x509.IPAddress(ipaddress.ip_address(a)) for a in addresses]
    cert = (
        x509.CertificateBuilder()
        .subject_name(subject)
        .issuer_name(subject)
        .public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(now - dt.timedelta(minutes=5))
        .not_valid_after(now + dt.timedelta(days=365))
        .add_extension(x509.SubjectAlternativeName(san), critical=False)
        .add_extension(x509.BasicConstraints(ca=True, path_length=None), critical=True)
        .sign(key, hashes.SHA256())
    )
    key_path.write_bytes(
        key.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8, serialization.NoEncryption())
    )
    key_path.chmod(0o600)
    cert_path.write_bytes(cert.public_bytes(serialization.Encoding.PEM))
    return cert_path, key_path
