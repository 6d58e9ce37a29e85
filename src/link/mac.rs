//! This station's MAC address on its interface to the drone (for `[drone] pair = true`: the drone flies only
//! for the station whose address it was given), through the system's routing and `getifaddrs`.

use std::net::IpAddr;

/// This station's MAC address on its network interface to `drone` (for `[drone] pair = true`), or why
/// there is none: the interface is the one the system routes the drone's address through.
pub fn station_mac(drone: IpAddr) -> Result<[u8; 6], String> {
    let any: IpAddr = match drone {
        IpAddr::V4(_) => [0, 0, 0, 0].into(),
        IpAddr::V6(_) => std::net::Ipv6Addr::UNSPECIFIED.into(),
    };
    // A connected UDP socket sends nothing; it only asks the system for the route.
    let probe = std::net::UdpSocket::bind((any, 0))
        .and_then(|p| p.connect((drone, 5556)).map(|()| p))
        .and_then(|p| p.local_addr())
        .map_err(|e| format!("no route to {drone}: {e}"))?;
    interface_mac(probe.ip()).and_then(|(name, mac)| {
        if mac == [0; 6] {
            Err(format!(
                "the interface to {drone} is {name} ({}), whose MAC address is {} (the drone would read it as unpaired)",
                probe.ip(),
                crate::params::Pairing::UNPAIRED
            ))
        } else {
            Ok(mac)
        }
    })
}

/// The name and MAC address of the interface holding `local`.
#[cfg(any(target_os = "linux", target_os = "android"))]
fn interface_mac(local: IpAddr) -> Result<(String, [u8; 6]), String> {
    let list = || {
        nix::ifaddrs::getifaddrs().map_err(|e| format!("cannot list the network interfaces: {e}"))
    };
    let name = list()?
        .find(|i| {
            i.address.as_ref().is_some_and(|a| {
                a.as_sockaddr_in().map(|s| IpAddr::from(s.ip())) == Some(local)
                    || a.as_sockaddr_in6().map(|s| IpAddr::from(s.ip())) == Some(local)
            })
        })
        .map(|i| i.interface_name)
        .ok_or_else(|| format!("no network interface holds {local}"))?;
    let mac = list()?
        .filter(|i| i.interface_name == name)
        .find_map(|i| i.address.as_ref()?.as_link_addr()?.addr())
        .ok_or_else(|| format!("the interface {name} ({local}) has no MAC address"))?;
    Ok((name, mac))
}

/// The name and MAC address of the interface holding `local`.
#[cfg(not(any(target_os = "linux", target_os = "android")))]
fn interface_mac(local: IpAddr) -> Result<(String, [u8; 6]), String> {
    Err(format!(
        "finding the MAC address of the interface holding {local} is done on Linux only"
    ))
}
