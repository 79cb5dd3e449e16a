//! MDF4 blocks read from the file's bytes: every block's header checked against the
//! file size before its links or data are touched, every linked list walked with a
//! visited set, so a hostile link, length or loop costs a damage note, never a panic.

use std::cell::RefCell;
use std::collections::{BTreeSet, HashSet};
use std::rc::Rc;

/// A block header: `##XX`, 4 reserved bytes, the block length and the link count.
pub(crate) const HEADER_BYTES: usize = 24;

/// The whole file, and the checks every block read goes through.
#[derive(Clone)]
pub(crate) struct MdfBytes<'a> {
    pub(crate) bytes: &'a [u8],
    /// The offset of every block read so far (shared by the clones): where a block
    /// whose length was never written must end at the latest.
    known: Rc<RefCell<BTreeSet<u64>>>,
}

/// One block: its id (`DG`, `CN`, ...), where it is, its links and its data section.
#[derive(Clone, Copy)]
pub(crate) struct Block<'a> {
    pub(crate) id: [u8; 2],
    pub(crate) offset: u64,
    links: &'a [u8],
    pub(crate) data: &'a [u8],
    /// Whether the declared length ran past the end of the file (data cut there).
    pub(crate) cut: bool,
}

impl<'a> Block<'a> {
    /// Link `index`, 0 (nil) where the block has fewer links.
    pub(crate) fn link(&self, index: usize) -> u64 {
        self.links
            .get(index * 8..index * 8 + 8)
            .map_or(0, |b| u64::from_le_bytes(b.try_into().unwrap_or_default()))
    }

    /// How many links the block has.
    pub(crate) fn link_count(&self) -> usize {
        self.links.len() / 8
    }

    /// The id as text (`DG`), for messages.
    pub(crate) fn name(&self) -> String {
        String::from_utf8_lossy(&self.id).into_owned()
    }

    pub(crate) fn u8_at(&self, at: usize) -> u8 {
        self.data.get(at).copied().unwrap_or(0)
    }

    pub(crate) fn u16_at(&self, at: usize) -> u16 {
        u16::from_le_bytes(self.array(at))
    }

    pub(crate) fn i16_at(&self, at: usize) -> i16 {
        i16::from_le_bytes(self.array(at))
    }

    pub(crate) fn u32_at(&self, at: usize) -> u32 {
        u32::from_le_bytes(self.array(at))
    }

    pub(crate) fn u64_at(&self, at: usize) -> u64 {
        u64::from_le_bytes(self.array(at))
    }

    pub(crate) fn f64_at(&self, at: usize) -> f64 {
        f64::from_le_bytes(self.array(at))
    }

    /// `N` bytes of the data section at `at`; zeros where the section is shorter (a
    /// short block reads as zero fields, which the callers treat as absent).
    fn array<const N: usize>(&self, at: usize) -> [u8; N] {
        let mut out = [0; N];
        if let Some(bytes) = self.data.get(at..at.saturating_add(N)) {
            out.copy_from_slice(bytes);
        }
        out
    }
}

impl<'a> MdfBytes<'a> {
    pub(crate) fn new(bytes: &'a [u8]) -> MdfBytes<'a> {
        MdfBytes {
            bytes,
            known: Rc::default(),
        }
    }

    /// The lowest offset of a block read so far that lies after `offset`.
    pub(crate) fn next_known_after(&self, offset: u64) -> Option<u64> {
        let after = offset.checked_add(1)?;
        self.known.borrow().range(after..).next().copied()
    }

    /// The block at `offset`, checked: its header inside the file, `##` and a length
    /// covering the header and links. A data section running past the end is cut at the
    /// end (`cut`): the caller decides whether that is recoverable.
    pub(crate) fn block(&self, offset: u64) -> Result<Block<'a>, String> {
        let size = self.bytes.len() as u64;
        let start = usize::try_from(offset).ok().filter(|&s| {
            s.checked_add(HEADER_BYTES)
                .is_some_and(|end| end <= self.bytes.len())
        });
        let Some(start) = start else {
            return Err(format!(
                "a link points to byte {offset}, past the end of the file ({size} bytes)"
            ));
        };
        let header = &self.bytes[start..start + HEADER_BYTES];
        if &header[..2] != b"##" {
            return Err(format!(
                "no block at byte {offset} (found {:?} where `##` was expected)",
                String::from_utf8_lossy(&header[..4])
            ));
        }
        let id = [header[2], header[3]];
        let length = u64::from_le_bytes(header[8..16].try_into().unwrap_or_default());
        let link_count = u64::from_le_bytes(header[16..24].try_into().unwrap_or_default());
        let links_bytes = link_count.checked_mul(8).filter(|&l| {
            l.checked_add(HEADER_BYTES as u64)
                .is_some_and(|need| need <= length)
        });
        let Some(links_bytes) = links_bytes else {
            return Err(format!(
                "the {} block at byte {offset} declares {link_count} links, more than its length of {length} bytes holds",
                String::from_utf8_lossy(&id)
            ));
        };
        let available = size - offset;
        let cut = length > available;
        // Data blocks cut by the end of the file are read up to it; any other block
        // cut is unreadable.
        if cut && !matches!(&id, b"DT" | b"SD" | b"RD") {
            return Err(format!(
                "the {} block at byte {offset} ({length} bytes) runs past the end of the file ({size} bytes)",
                String::from_utf8_lossy(&id)
            ));
        }
        let length = length.min(available) as usize;
        let links_end = HEADER_BYTES + links_bytes as usize;
        if links_end > length {
            return Err(format!(
                "the {} block at byte {offset} is cut by the end of the file inside its links",
                String::from_utf8_lossy(&id)
            ));
        }
        let block = &self.bytes[start..start + length];
        self.known.borrow_mut().insert(offset);
        Ok(Block {
            id,
            offset,
            links: &block[HEADER_BYTES..links_end],
            data: &block[links_end..],
            cut,
        })
    }

    /// The block at `offset`, which must be a `want` block.
    pub(crate) fn expect(&self, offset: u64, want: &[u8; 2]) -> Result<Block<'a>, String> {
        let block = self.block(offset)?;
        if &block.id != want {
            return Err(format!(
                "byte {offset}: a {} block where a {} block was expected",
                block.name(),
                String::from_utf8_lossy(want)
            ));
        }
        Ok(block)
    }

    /// A linked list of `want` blocks from `first`, each's next link at `next_link`:
    /// stops at a nil link, a bad block (noted in `damage`) or a loop (noted).
    pub(crate) fn chain(
        &self,
        first: u64,
        want: &[u8; 2],
        next_link: usize,
        damage: &mut Vec<String>,
    ) -> Vec<Block<'a>> {
        self.chain_once(first, want, next_link, &mut HashSet::new(), damage)
    }

    /// [`chain`](Self::chain), and also stopped (noted) at a block already in `listed`,
    /// which it adds its blocks to: lists that share blocks (several groups linking one
    /// channel list) read each block once over the whole file, not once per list.
    pub(crate) fn chain_once(
        &self,
        first: u64,
        want: &[u8; 2],
        next_link: usize,
        listed: &mut HashSet<u64>,
        damage: &mut Vec<String>,
    ) -> Vec<Block<'a>> {
        let mut seen = HashSet::new();
        let mut blocks = Vec::new();
        let mut at = first;
        while at != 0 {
            if !seen.insert(at) {
                damage.push(format!(
                    "the list of {} blocks loops back to byte {at}: stopped there",
                    String::from_utf8_lossy(want)
                ));
                break;
            }
            if !listed.insert(at) {
                damage.push(format!(
                    "the {} block at byte {at} is already in another list (lists sharing blocks): this list stopped there",
                    String::from_utf8_lossy(want)
                ));
                break;
            }
            match self.expect(at, want) {
                Ok(block) => {
                    at = block.link(next_link);
                    blocks.push(block);
                }
                Err(why) => {
                    damage.push(why);
                    break;
                }
            }
        }
        blocks
    }

    /// The text of a TX or MD block (`None` for a nil link, a bad block or another
    /// kind): UTF-8 up to the first NUL, lossily.
    pub(crate) fn text(&self, offset: u64) -> Option<String> {
        if offset == 0 {
            return None;
        }
        let block = self.block(offset).ok()?;
        if &block.id != b"TX" && &block.id != b"MD" {
            return None;
        }
        let end = memchr::memchr(0, block.data).unwrap_or(block.data.len());
        Some(
            String::from_utf8_lossy(&block.data[..end])
                .trim()
                .to_string(),
        )
    }
}

/// The value of an XML element `<tag>..</tag>` (or `<e name="tag">..</e>`) in an MD
/// block's text, unescaped; the first occurrence.
pub(crate) fn xml_field(xml: &str, tag: &str) -> Option<String> {
    let open = format!("<{tag}>");
    let close = format!("</{tag}>");
    if let Some(start) = xml.find(&open) {
        let rest = &xml[start + open.len()..];
        let end = rest.find(&close)?;
        return Some(unescape(&rest[..end]));
    }
    None
}

/// Every `<e name="KEY" ...>VALUE</e>` of an MD block's common properties, in order.
pub(crate) fn xml_properties(xml: &str) -> Vec<(String, String)> {
    let mut pairs = Vec::new();
    let mut rest = xml;
    while let Some(start) = rest.find("<e name=\"") {
        rest = &rest[start + 9..];
        let Some(name_end) = rest.find('"') else {
            break;
        };
        let key = unescape(&rest[..name_end]);
        let Some(tag_end) = rest.find('>') else {
            break;
        };
        if rest[..tag_end].ends_with('/') {
            rest = &rest[tag_end + 1..];
            continue;
        }
        let body = &rest[tag_end + 1..];
        let Some(value_end) = body.find("</e>") else {
            break;
        };
        pairs.push((key, unescape(&body[..value_end])));
        rest = &body[value_end..];
    }
    pairs
}

fn unescape(text: &str) -> String {
    text.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&amp;", "&")
        .trim()
        .to_string()
}
