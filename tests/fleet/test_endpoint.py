from __future__ import annotations

import pytest

from swarmctl.errors import UserError
from swarmctl.fleet import parse_endpoint


@pytest.mark.parametrize(
    ("text", "scheme", "host", "port"),
    [
        ("udpin:0.0.0.0:14550", "udpin", "0.0.0.0", 14550),
        ("udp:127.0.0.1:14540", "udpin", "127.0.0.1", 14540),
        ("udpout:10.0.0.5:14555", "udpout", "10.0.0.5", 14555),
        ("tcp:127.0.0.1:5760", "tcp", "127.0.0.1", 5760),
        ("tcpin:0.0.0.0:5770", "tcpin", "0.0.0.0", 5770),
        ("udpin://0.0.0.0:14540", "udpin", "0.0.0.0", 14540),
        ("UDPIN::14550", "udpin", "0.0.0.0", 14550),
        ("udpin:127.0.0.1:0", "udpin", "127.0.0.1", 0),
    ],
)
def test_network_endpoints_parse(text, scheme, host, port):
    ep = parse_endpoint(text)
    assert (ep.scheme, ep.host, ep.port, ep.text) == (scheme, host, port, text)


@pytest.mark.parametrize(
    ("text", "device", "baud"),
    [
        ("/dev/ttyUSB0", "/dev/ttyUSB0", 57600),
        ("/dev/ttyUSB0:921600", "/dev/ttyUSB0", 921600),
        ("serial:/dev/ttyACM0:115200", "/dev/ttyACM0", 115200),
        ("serial:/dev/ttyACM0", "/dev/ttyACM0", 57600),
    ],
)
def test_serial_endpoints_parse(text, device, baud):
    ep = parse_endpoint(text)
    assert (ep.scheme, ep.device, ep.baud) == ("serial", device, baud)


@pytest.mark.parametrize(
    "text",
    [
        "localhost",
        "udpin:14550",
        "udpin:host:port",
        "udpin:127.0.0.1:70000",
        "http://127.0.0.1:80",
        "tcp:127.0.0.1:0",
        "serial:/dev/ttyUSB0:fast",
        "",
    ],
)
def test_bad_endpoint_is_a_user_error_naming_it(text):
    with pytest.raises(UserError) as info:
        parse_endpoint(text)
    assert f"'{text}'" in str(info.value)
    assert "\n" not in str(info.value)


async def test_serial_without_pyserial_is_a_clear_user_error():
    try:
        import serial  # noqa: F401
    except ImportError:
        pass
    else:
        pytest.skip("pyserial is installed here")
    from swarmctl.fleet import Link

    with pytest.raises(UserError, match="install pyserial"):
        await Link("/dev/ttyUSB0:57600").open()
